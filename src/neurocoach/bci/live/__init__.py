"""The live lab's machinery: streams in, windows cut on the LSL clock, decisions out.

What is here is paradigm-free: pinned Lab Streaming Layer inlets that survive a stream
that drops (:mod:`~neurocoach.bci.live.streams`), the clock offsets and drift of each
source (:mod:`~neurocoach.bci.live.clock`), a sample buffer that cuts trial windows by
sample index and refuses gaps and NaN (:mod:`~neurocoach.bci.live.buffer`), causal
filters that keep their state across chunks (:mod:`~neurocoach.bci.live.filters`),
the lab's configuration file (:mod:`~neurocoach.bci.live.config`), the XDF recording
(:mod:`~neurocoach.bci.live.recording`) and the loop's outputs and its robot link
(:mod:`~neurocoach.bci.live.outlets`). The paradigms (seed 000's and seed 001's
trials, their calibration and learners) and the session that runs them are in
:mod:`neurocoach.experiments.live`.

LSL has no authentication: any host on the network can publish a stream with any
name. The loop pins every stream by ``source_id`` (and host, where the lab's config
names one), and a lab should run its LSL streams on its own network.
"""
