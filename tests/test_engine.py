"""Engines: the same seeds give the same results files here and as tasks on a Ray cluster.

The Ray half runs against a real cluster (``ray start --head``, two CPUs) inside a
network namespace that holds only the loopback interface (``unshare -n``, then ``ip link
set lo up``): outside one, Ray would advertise the machine's network address. Each of
the three studies an engine can spread (seed 002's runs, ``learn compare``'s parts, seed
001's participants) runs there (``tests/ray_session.py``), seed 002's and the
comparison's also stopped part-way and resumed by the command under Ray, and each results
file is compared with the one the local engine writes here.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from engine_runs import SEED001_ARGS, compare_config, seed002_config
from neurocoach._validate import InputError
from neurocoach.cli import main
from neurocoach.engine import LocalEngine, RayEngine, make_engine
from neurocoach.experiments.seed000 import learn_compare as lc
from neurocoach.experiments.seed002 import study as s2
from neurocoach.store.run_dir import new_run_dir

HERE = Path(__file__).resolve().parent
#: What may differ between engines: where and how long it ran, and the versions.
WHERE = ("engine", "wall_s", "timing_s", "versions")


def _square_and_pid(x: int) -> tuple[int, int]:
    return x * x, os.getpid()


@pytest.mark.parametrize("n_jobs", [1, 2])
def test_local_engine_yields_results_in_the_order_of_the_jobs(n_jobs):
    with LocalEngine(n_jobs) as engine:
        out = list(engine.imap(_square_and_pid, [(i,) for i in range(6)]))
    assert [r for r, _ in out] == [i * i for i in range(6)]
    pids = {pid for _, pid in out}
    assert (pids == {os.getpid()}) if n_jobs == 1 else (os.getpid() not in pids)
    assert engine.in_process == (n_jobs == 1) and engine.workers == n_jobs


@pytest.mark.parametrize("kwargs, words", [
    (dict(name="mpi"), ["--engine", "'mpi'", "local", "ray"]),
    (dict(name="local", address="127.0.0.1:6379"), ["--address", "--engine ray"]),
    (dict(name="local", n_jobs=0), ["n_jobs", "[1, 64]"]),
    (dict(name="ray", address="127.0.0.1:1"), ["127.0.0.1:1", "no Ray cluster answers"]),
    (dict(name="ray", address="head-node"), ["host:port", "'head-node'"]),
    (dict(name="ray", address="a b:1"), ["--address", "'a b:1'"]),
])
def test_bad_engines_are_one_line(kwargs, words):
    with pytest.raises(InputError) as err:
        make_engine(**kwargs)
    assert all(w in str(err.value) for w in words) and "\n" not in str(err.value)


@pytest.mark.parametrize("command", [["experiment", "seed002"], ["experiment", "seed001"],
                                     ["learn", "compare"]])
def test_a_cluster_that_does_not_answer_is_refused_before_any_file(command, tmp_path, capsys):
    out = tmp_path / "run"
    code = main([*command, "--engine", "ray", "--address", "127.0.0.1:1", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "no Ray cluster answers" in err
    assert not out.exists()


def _without(data, keys=WHERE):
    """``data`` with ``keys`` dropped at every depth."""
    if isinstance(data, dict):
        return {k: _without(v, keys) for k, v in data.items() if k not in keys}
    if isinstance(data, list):
        return [_without(v, keys) for v in data]
    return data


def _read(path: Path):
    return _without(json.loads(path.read_text()))


def _can_unshare() -> str | None:
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "needs unshare and ip (util-linux, iproute2)"
    probe = subprocess.run(["unshare", "-n", "-p", "-f", "-m", "--mount-proc", "--kill-child",
                            "ip", "link", "set", "lo", "up"], capture_output=True, text=True)
    return None if probe.returncode == 0 else f"unshare -n is not allowed here: {probe.stderr}"


@pytest.fixture(scope="module")
def ray_runs(tmp_path_factory):
    """Every study run as Ray tasks on a two-CPU cluster on loopback (``ray_session.py``),
    in a network and PID namespace of its own, and the same runs under the local engine
    here: (Ray's directory, the local one, the local comparison's results)."""
    reason = _can_unshare()
    try:
        import ray  # noqa: F401
    except ImportError:
        reason = reason or "needs Ray (the [ray] extra)"
    if reason:
        if os.environ.get("NEUROCOACH_REQUIRE_RAY_CLUSTER"):  # CI: never skipped
            pytest.fail(reason)
        pytest.skip(reason)
    base = tmp_path_factory.mktemp("ray")
    out = base / "out"
    out.mkdir()
    token = base / "auth_token"
    token.write_text(secrets.token_hex(32))
    ray = Path(sys.executable).with_name("ray")
    script = (
        "set -e; ip link set lo up; "
        f"{ray} start --head --node-ip-address 127.0.0.1 --port 6399 --num-cpus 2 "
        f"--include-dashboard false --disable-usage-stats --temp-dir {base / 'ray'} "
        "> /dev/null; "
        f"{sys.executable} {HERE / 'ray_session.py'} {out} 127.0.0.1:6399")
    env = {**os.environ, "RAY_AUTH_TOKEN_PATH": str(token), "RAY_USAGE_STATS_ENABLED": "0"}
    # its own network (loopback only) and its own processes: when bash, the namespace's
    # first process, ends, the kernel ends the cluster with it (no `ray stop`, which
    # would look for Ray processes machine-wide)
    log = base / "session.log"  # a file, not a pipe: nothing blocks the session
    with log.open("w") as sink:
        session = subprocess.Popen(["unshare", "-n", "-p", "-f", "-m", "--mount-proc",
                                    "--kill-child", "bash", "-c", script], env=env,
                                   stdout=sink, stderr=subprocess.STDOUT)
    try:
        # meanwhile, the local engine's runs here (the Ray session idles for seconds at a
        # time: starting, importing, stopping)
        local = base / "local"
        s2.run(new_run_dir(local / "seed002", s2.KIND, resumable=True), seed002_config(), 3)
        compare = lc.run(local / "compare", compare_config(), rng_seed=3)
        assert main(["experiment", "seed001", *SEED001_ARGS, "--out",
                     str(local / "seed001")]) == 0
        session.wait(timeout=600)
    finally:
        if session.poll() is None:
            session.kill()
            session.wait()
    assert session.returncode == 0, log.read_text()[-6000:]
    codes = json.loads((out / "exit_codes.json").read_text())
    worker_error = codes.pop("worker error")
    assert codes == {"seed002 --resume": 0, "seed001": 0, "learn compare --resume": 0}
    assert worker_error.startswith("InputError: ") and "shared" in worker_error, worker_error
    return out, local, compare


def test_seed002_under_ray_writes_the_local_results_and_a_stopped_one_resumes(ray_runs):
    ray_runs, local, _ = ray_runs
    local = local / "seed002"
    there = ray_runs / "seed002"
    assert _read(there / "seed002.json") == _read(local / "seed002.json")
    for result in sorted((local / "runs").glob("*/result.json")):
        assert _read(there / result.relative_to(local)) == _read(result)
    ran = json.loads((there / "seed002.json").read_text())["engine"]
    assert ran == {"name": "ray", "address": "127.0.0.1:6399", "workers": 2}
    # stopped as the first result came back: the runs finished then were read back, not
    # trained again; at least one had not (three jobs on two CPUs) and the resume
    # trained it. A run stopped after its last checkpoint continues from it, which need
    # not give the uninterrupted numbers (train.py); one that restarted does give them.
    stopped = ray_runs / "seed002-stopped"
    finished = json.loads((stopped / "finished_at_stop.json").read_text())
    assert 1 <= len(finished) < len(s2.plan_runs(seed002_config()))
    for name, mtime_ns in finished.items():
        assert (stopped / name).stat().st_mtime_ns == mtime_ns
    results = sorted((stopped / "runs").glob("*/result.json"))
    assert len(results) == len(s2.plan_runs(seed002_config()))
    for result in results:
        data = json.loads(result.read_text())
        if data["resumed_from"] is None:
            assert _read(result) == _read(local / result.relative_to(stopped))
    assert json.loads((stopped / "seed002.json").read_text())["results"][0]["seeds"] == 3


def test_learn_compare_under_ray_uninterrupted_and_resumed_writes_the_local_results(
        ray_runs):
    ray_runs, _, local = ray_runs
    expected = _without(json.loads(json.dumps(local)))
    assert _read(ray_runs / "compare" / lc.RESULTS_FILENAME) == expected
    assert _read(ray_runs / "compare-stopped" / lc.RESULTS_FILENAME) == expected
    # the local engine split the tables over 1 x 4 parts, Ray over 2 x 4: no number moved
    assert local["engine"] == {"name": "local", "n_jobs": 1}


def test_seed001_under_ray_writes_the_local_results(ray_runs):
    ray_runs, local, _ = ray_runs
    assert _read(ray_runs / "seed001" / "seed001.json") == _read(local / "seed001" /
                                                                   "seed001.json")


def test_a_worker_that_runs_other_code_refuses_the_job():
    from neurocoach import engine as eng

    here = eng._this_code()
    assert eng._checked_call(here, _square_and_pid, 3)[0] == 9
    other = ("0.0.1", "f" * 64)
    with pytest.raises(InputError, match=r"runs neurocoach .* this command 0\.0\.1 "
                                         r"\(source ffffffffffff\)"):
        eng._checked_call(other, _square_and_pid, 3)
    assert here[1] == eng._this_code()[1] and len(here[1]) == 64


def test_ray_engine_without_ray_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(InputError, match=r"pip install 'neurocoach\[ray\]'"):
        RayEngine()
