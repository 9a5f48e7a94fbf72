"""Saving a trained detector without pickle (skops), with what it needs to be used again.

A detector file (``.skops``, skops' zip format, which rebuilds objects from their
state) holds the fitted pipeline and a JSON header: channel names, sampling rate,
filter settings, task, class labels, package versions.

A detector file may come from anyone, so :func:`load_detector` reads the file's schema
before skops builds anything, and refuses it, with one line and nothing run, unless
every node in it is one of :data:`TRUSTED_TYPES`: the exact classes, arrays,
containers and functions neurocoach's decoders are made of, each with the one skops
loader that builds it. A node that names any other function or constructor
(``builtins.exec``, ``os.system``, a numpy testing helper, ``functools.partial``, a
bound method) is refused, even where skops' own defaults would trust it. The header is
then checked against the data the detector will be used on: other channels or another
rate fail with a message that says what the detector needs.
"""

from __future__ import annotations

import json
import logging
import zipfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from neurocoach._validate import InputError, check_float

__all__ = ["save_detector", "load_detector", "TRUSTED_TYPES"]

logger = logging.getLogger(__name__)

_CONTAINERS = {f"builtins.{name}" for name in
               ("dict", "list", "tuple", "str", "int", "float", "bool", "NoneType", "bytes")}
_ARRAYS = {f"numpy.{name}" for name in ("ndarray", "float64", "float32", "int64", "int32",
                                        "int8", "uint8", "bool_", "bool", "complex128")}
_ESTIMATORS = {
    # neurocoach's transformers and classifiers
    "neurocoach.eeg.channel_selection.AnovaChannelSelector",
    "neurocoach.eeg.decoders.CascadeForwardNet", "neurocoach.eeg.decoders.FunctionalTree",
    "neurocoach.eeg.erp_features.Flatten", "neurocoach.eeg.erp_features.TimeWindowSamples",
    "neurocoach.eeg.features.AAR", "neurocoach.eeg.features.AARFeatures",
    "neurocoach.eeg.features.BinMeans", "neurocoach.eeg.features.WaveletEnergy",
    "neurocoach.eeg.filters.Bandpass", "neurocoach.eeg.filters.Notch",
    "neurocoach.eeg.filters.Resample",
    "neurocoach.eeg.montages.BipolarMontage", "neurocoach.eeg.preprocess.ChebyshevBandpass",
    "neurocoach.eeg.preprocess.CommonAverageReference",
    "neurocoach.eeg.preprocess.PickChannels", "neurocoach.eeg.preprocess.TimeWindow",
    # pyRiemann's
    "pyriemann.estimation.XdawnCovariances", "pyriemann.spatialfilters.Xdawn",
    "pyriemann.tangentspace.TangentSpace",
    # scikit-learn's
    "sklearn.discriminant_analysis.LinearDiscriminantAnalysis",
    "sklearn.discriminant_analysis.QuadraticDiscriminantAnalysis",
    "sklearn.ensemble._weight_boosting.AdaBoostClassifier",
    "sklearn.linear_model._logistic.LogisticRegression",
    "sklearn.metrics._scorer._Scorer", "sklearn.model_selection._search.GridSearchCV",
    "sklearn.model_selection._split.StratifiedKFold", "sklearn.naive_bayes.GaussianNB",
    "sklearn.neural_network._multilayer_perceptron.MLPClassifier",
    "sklearn.pipeline.Pipeline", "sklearn.preprocessing._data.StandardScaler",
    "sklearn.preprocessing._label.LabelBinarizer", "sklearn.svm._classes.SVC",
    "sklearn.tree._classes.DecisionTreeClassifier",
}

TRUSTED_TYPES: dict[str, frozenset[str]] = {
    "DictNode": frozenset({"builtins.dict"}),
    "ListNode": frozenset({"builtins.list"}),
    "TupleNode": frozenset({"builtins.tuple"}),
    "JsonNode": frozenset(_CONTAINERS),
    "TypeNode": frozenset(_CONTAINERS | _ARRAYS),
    "NdArrayNode": frozenset(_ARRAYS),
    "MaskedArrayNode": frozenset({"numpy.ma.MaskedArray", "numpy.ma.core.MaskedArray"}),
    "RandomStateNode": frozenset({"numpy.random.mtrand.RandomState"}),
    "ObjectNode": frozenset(_ESTIMATORS),
    "TreeNode": frozenset({"sklearn.tree._tree.Tree"}),
    # the one function a decoder holds: the grid search's scorer
    "FunctionNode": frozenset({"sklearn.metrics._classification.accuracy_score"}),
}
"""skops loader -> the exact ``module.name`` types a detector file may hold with it.

The list is what neurocoach's decoders are made of (every detector pair, every
classifier of :func:`~neurocoach.eeg.decoders.make_classifier`, xDAWN + tangent space,
the Table III grid search and seed 001's decoder, fitted and saved: the test
``test_every_decoder_neurocoach_saves_loads_under_the_exact_list`` keeps it so). Any
other node, loader or type is refused before anything is built."""
_FORMAT = "neurocoach-detector/1"


def _nodes(node: object) -> Iterator[dict]:
    """Every skops schema node (a dict with ``__loader__``) in a schema, depth first."""
    if isinstance(node, dict):
        if "__loader__" in node:
            yield node
        for value in node.values():
            yield from _nodes(value)
    elif isinstance(node, list):
        for value in node:
            yield from _nodes(value)


def _refused_node(path: Path) -> str | None:
    """What in the file's schema is not on :data:`TRUSTED_TYPES` (None when nothing)."""
    try:
        with zipfile.ZipFile(path) as archive:
            schema = json.loads(archive.read("schema.json"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError,
            OSError) as err:
        return f"no readable skops schema ({type(err).__name__})"
    for node in _nodes(schema):
        loader = node.get("__loader__")
        name = f"{node.get('__module__')}.{node.get('__class__')}"
        if loader not in TRUSTED_TYPES:
            return f"a {loader!r} node ({name})"
        if name not in TRUSTED_TYPES[loader]:
            return f"{name!r} (a {loader})"
    return None


def save_detector(path: str | Path, pipeline, *, channels: Sequence[str], sfreq_hz: float,
                  filters: dict | None = None, task: str = "errp",
                  classes: Sequence | None = None) -> Path:
    """Write a fitted pipeline and its header, whole or not at all; refuses to overwrite.

    Parameters
    ----------
    path : str or Path
        Target file (``.skops`` appended when missing).
    pipeline : sklearn estimator
        A fitted pipeline taking epochs ``(n, len(channels), n_times)``.
    channels : sequence of str
        Channel names the pipeline expects, in order.
    sfreq_hz : float
        Sampling rate the pipeline expects, Hz.
    filters : dict, optional
        Filter settings (band, order, type, causal, notch), JSON-serialisable.
    task : str
        What it detects (``'erd'``, ``'errp'``, ``'errp5'``).
    classes : sequence, optional
        Class labels, in the order of the pipeline's outputs.
    """
    import skops.io

    from neurocoach.store.run_dir import versions, write_exclusive

    path = Path(path)
    if path.suffix != ".skops":
        path = path.with_name(path.name + ".skops")
    if path.exists():
        raise InputError(f"{path} already exists; it is never overwritten.")
    header = {"format": _FORMAT, "channels": list(channels),
              "sfreq_hz": check_float("sfreq_hz", sfreq_hz, min_value=0.0,
                                      min_inclusive=False),
              "filters": filters or {}, "task": task,
              "classes": [str(c) for c in (classes if classes is not None
                                           else getattr(pipeline, "classes_", []))],
              "versions": versions()}
    write_exclusive(path, lambda handle: skops.io.dump(
        {"header": json.dumps(header), "model": pipeline}, handle))
    return path


def load_detector(path: str | Path, *, channels: Sequence[str] | None = None,
                  sfreq_hz: float | None = None) -> tuple[object, dict]:
    """Load a detector written by :func:`save_detector`.

    Parameters
    ----------
    path : str or Path
        The ``.skops`` file.
    channels : sequence of str, optional
        Channels of the data it will see; must equal the stored ones (same order).
    sfreq_hz : float, optional
        Rate of that data; must equal the stored rate.

    Returns
    -------
    pipeline : sklearn estimator
    header : dict
    """
    import skops.io

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such detector file.")
    refused = _refused_node(path)
    if refused is not None:
        raise InputError(f"{path}: holds {refused}, which no neurocoach detector is made "
                         "of; refusing to load it (nothing in it was run).")
    try:
        untrusted = skops.io.get_untrusted_types(file=path)
        obj = skops.io.load(path, trusted=untrusted)  # all of them on TRUSTED_TYPES
    except Exception as err:  # a schema that passed the list but not skops: damaged
        raise InputError(f"{path}: not a readable detector file ({type(err).__name__}); "
                         "it may be truncated.") from None
    try:
        header = json.loads(obj["header"])
        model = obj["model"]
    except (TypeError, KeyError, json.JSONDecodeError):
        raise InputError(f"{path}: no detector header; was it written by "
                         "save_detector?") from None
    if header.get("format") != _FORMAT:
        raise InputError(f"{path}: unknown detector format {header.get('format')!r}.")
    if channels is not None and list(channels) != header["channels"]:
        missing = [c for c in header["channels"] if c not in channels]
        detail = f"missing {missing}" if missing else "in another order"
        raise InputError(
            f"{path}: the detector was trained on channels {header['channels']}; the data "
            f"has {list(channels)} ({detail}). Pick and order the channels to match.")
    if sfreq_hz is not None and abs(float(sfreq_hz) - header["sfreq_hz"]) > 1e-9:
        raise InputError(
            f"{path}: the detector was trained at {header['sfreq_hz']:g} Hz; the data is at "
            f"{float(sfreq_hz):g} Hz. Resample the data to {header['sfreq_hz']:g} Hz first.")
    return model, header
