"""Detector files from someone else: crafted ones are refused before anything is built.

Each crafted file is a real skops file whose schema names a function or constructor
that would run its argument (``builtins.exec``, ``builtins.eval``, ``os.system``, a
numpy helper that runs a string, a ``functools.partial`` of them). The payload would
write a marker file; every test checks the marker is absent, so a refusal after the
fact cannot pass.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import skops.io

from neurocoach._validate import InputError
from neurocoach.eeg.persistence import TRUSTED_TYPES, load_detector, save_detector


def _rewrite_schema(path: Path, out: Path, edit) -> Path:
    """Copy a skops file with its schema passed through ``edit(schema) -> schema``."""
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "schema.json":
                data = json.dumps(edit(json.loads(data))).encode()
            dst.writestr(item, data)
    return out


def _payload(marker: Path) -> str:
    return f"open({str(marker)!r}, 'w').write('ran')"


def _dumped(tmp_path: Path, model) -> Path:
    """A real skops file holding ``model`` under a detector-shaped header."""
    path = tmp_path / "evil.skops"
    skops.io.dump({"header": json.dumps({"format": "neurocoach-detector/1"}),
                   "model": model}, path)
    return path


def _renamed_object(tmp_path: Path, module: str, name: str) -> Path:
    """An object node whose class is renamed to ``module.name`` (built by __new__ and
    __setstate__ from the file's state)."""
    from sklearn.preprocessing import StandardScaler

    path = _dumped(tmp_path, StandardScaler())

    def edit(schema):
        schema["content"]["model"].update({"__module__": module, "__class__": name})
        return schema
    return _rewrite_schema(path, tmp_path / "renamed.skops", edit)


def _crafted(tmp_path: Path, name: str, marker: Path) -> Path:
    import functools
    import operator

    from numpy.testing._private.utils import runstring
    from sklearn.preprocessing import StandardScaler

    code = _payload(marker)
    models = {
        "builtins.exec": lambda: exec,
        "builtins.eval": lambda: eval,
        "os.system": lambda: os.system,
        "numpy helper (runstring)": lambda: runstring,
        "partial(builtins.exec)": lambda: functools.partial(exec, code),
        "partial(builtins.eval)": lambda: functools.partial(eval, code),
        "partial(os.system)": lambda: functools.partial(os.system, f"touch {marker}"),
        "partial(numpy helper)": lambda: functools.partial(runstring, code, {}),
        "a bound method": lambda: StandardScaler().fit,
        "an operator function": lambda: operator.methodcaller("system", f"touch {marker}"),
    }
    if name == "object node of os.system":
        return _renamed_object(tmp_path, "os", "system")
    return _dumped(tmp_path, models[name]())


CRAFTED = ("builtins.exec", "builtins.eval", "os.system", "numpy helper (runstring)",
           "partial(builtins.exec)", "partial(builtins.eval)", "partial(os.system)",
           "partial(numpy helper)", "a bound method", "an operator function",
           "object node of os.system")


@pytest.mark.parametrize("name", CRAFTED)
def test_a_crafted_detector_is_refused_without_running_anything(tmp_path, name):
    marker = tmp_path / "ran"
    evil = _crafted(tmp_path, name, marker)
    with pytest.raises(InputError, match="refusing to load it") as err:
        load_detector(evil)
    assert len(str(err.value).splitlines()) == 1
    assert not marker.exists()


def test_skops_itself_would_have_built_the_partial(tmp_path):
    # the crafted files are live: with skops' own check alone (its defaults plus the
    # types it reports, as the old loader passed), the partial of exec is built
    marker = tmp_path / "ran"
    evil = _crafted(tmp_path, "partial(builtins.exec)", marker)
    untrusted = skops.io.get_untrusted_types(file=evil)
    assert "builtins.exec" in untrusted
    obj = skops.io.load(evil, trusted=untrusted)
    obj["model"]()  # what a pipeline step would do with it
    assert marker.exists()


def test_the_cli_refuses_a_crafted_decoder_with_one_line_and_exit_2(tmp_path):
    marker = tmp_path / "ran"
    evil = _crafted(tmp_path, "partial(builtins.exec)", marker)
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "neurocoach", "experiment", "seed001", "--participant", "P1",
         "--decoder", str(evil), "--out", str(out)],
        capture_output=True, text=True, timeout=300, env=dict(os.environ, MUJOCO_GL="egl"))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "refusing to load it" in lines[0]
    assert "Traceback" not in proc.stderr
    assert not marker.exists() and not out.exists()


def test_a_file_that_is_not_a_skops_zip_is_refused(tmp_path):
    bad = tmp_path / "bad.skops"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(InputError, match="no readable skops schema"):
        load_detector(bad)


def _fitted_decoders():
    """Every pipeline neurocoach saves, fitted on small data."""
    from neurocoach.eeg import detectors as det
    from neurocoach.eeg.decoders import (
        CLASSIFIERS,
        make_classifier,
        make_svm_grid_search,
        make_xdawn_ts_lr,
    )
    from neurocoach.eeg.simulate import DEFAULT_PARAMS
    from neurocoach.eeg.simulate_seed001 import SEED001_CHANNELS
    from neurocoach.experiments.seed001.simulation import make_seed001_decoder

    rng = np.random.default_rng(0)
    y = np.r_[np.zeros(30, int), np.ones(30, int)]
    trials = rng.normal(size=(60, 7, int(6 * DEFAULT_PARAMS.sfreq_hz))) * 1e-5
    out = {}
    for pair in det.DETECTOR_PAIRS:
        erd, errp = det.make_detector_pair(pair)
        out[f"{pair} erd"], out[f"{pair} errp"] = (erd, trials, y), (errp, trials, y)
    features = rng.normal(size=(60, 12))
    for name in CLASSIFIERS:
        out[name] = (make_classifier(name), features, y)
    out["svm grid search"] = (make_svm_grid_search(), features, y)
    epochs = rng.normal(size=(60, 32, 300)) * 1e-5
    out["seed 001 decoder"] = (make_seed001_decoder(list(SEED001_CHANNELS), 256.0), epochs,
                               np.arange(60) % 5)
    out["xdawn + tangent space"] = (make_xdawn_ts_lr(2), epochs, y)
    # the building blocks a lab may put in a detector of its own
    from sklearn.pipeline import make_pipeline

    from neurocoach.eeg.channel_selection import AnovaChannelSelector
    from neurocoach.eeg.erp_features import Flatten
    from neurocoach.eeg.features import AAR
    from neurocoach.eeg.filters import Bandpass, Notch, Resample

    out["filters, resampling, channel selection"] = (make_pipeline(
        Notch(50.0, 256.0), Bandpass(0.5, 10.0, 256.0), Resample(256.0, 64.0),
        AnovaChannelSelector(4), Flatten(), make_classifier("lda_shrinkage")), epochs, y)
    out["AAR"] = (make_pipeline(AAR(), make_classifier("lda_shrinkage")),
                  epochs[:, :2, :100], y)
    return out


def test_every_decoder_neurocoach_saves_loads_under_the_exact_list(tmp_path):
    for name, (pipe, X, y) in _fitted_decoders().items():
        pipe.fit(X, y)
        path = save_detector(tmp_path / name.replace(" ", "_"), pipe, channels=["a"],
                             sfreq_hz=200.0)
        model, _ = load_detector(path)
        np.testing.assert_array_equal(model.predict(X), pipe.predict(X), err_msg=name)


def test_the_list_names_exact_types_not_modules():
    names = {n for types in TRUSTED_TYPES.values() for n in types}
    assert "builtins.exec" not in names and "builtins.eval" not in names
    assert all(n.count(".") >= 1 and not n.endswith(".") for n in names)
    assert "PartialNode" not in TRUSTED_TYPES and "MethodNode" not in TRUSTED_TYPES
