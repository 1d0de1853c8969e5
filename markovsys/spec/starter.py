"""Starter specs for ``markovsys init``: a commented spec, and a model module to go with it.

:func:`write_starter` writes, into one folder,

* ``NAME.yaml``: a small, commented spec (two pumps on one power supply, with
  repair, ``requires``, a mission interval and three classes) whose first line
  is the editor modeline ``# yaml-language-server: $schema=spec-v1.json``;
* ``spec-v1.json``: the JSON Schema of the format (:func:`markovsys.spec.spec_schema`)
  that the modeline names. A copy beside the spec, not a path into the
  installed package: it works offline, in any editor that uses the YAML
  language server, for everyone who gets the folder (a path into a virtual
  environment would hold only on the machine that wrote it);
* with ``model="python"``, ``NAME_model.py``: a behavioural model implementing
  the plugin protocol (:mod:`markovsys.evaluation.plugins`) with its contract,
  every method documented; the spec names it as ``NAME_model:NameModel``
  (characters of NAME that cannot be in a Python name become ``_``).

Nothing is overwritten: if a file to be written exists (``spec-v1.json`` only
when its content differs), nothing is written. Both starters pass ``markovsys
validate`` and ``markovsys run`` as written.

Examples
--------
>>> starter_names("pumping-station")
('pumping_station_model', 'PumpingStationModel')
>>> import markovsys as ms
>>> ms.loads_spec(starter_spec("demo", "table")).name
'demo'
"""

from __future__ import annotations

import json
import os
import re

from ..errors import MarkovsysError, SpecError
from .load import spec_schema

__all__ = ["STARTER_MODELS", "SCHEMA_FILE", "starter_names", "starter_spec", "starter_model",
           "write_starter"]

#: The kinds of behavioural model a starter can use.
STARTER_MODELS = ("table", "python")
#: The file name of the schema copy beside a starter spec (and of its modeline).
SCHEMA_FILE = "spec-v1.json"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")

_SPEC = """\
# yaml-language-server: $schema=spec-v1.json
# <<NAME>>: a starter spec written by `markovsys init`. Edit it, then
#   markovsys validate <<NAME>>.yaml   check it (and that the model accepts it)
#   markovsys states <<NAME>>.yaml     list the generated states and their labels
#   markovsys run <<NAME>>.yaml        solve, evaluate every state, classify, report
# Every key is described in spec-v1.json beside this file (the JSON Schema: an editor
# with the YAML language server shows it on hover and completes keys) and in the
# documentation of markovsys, page "Spec format (version 1)" (docs/spec-format.md).
markovsys: 1                     # spec format version
name: <<NAME>>                   # names the results folder, results/<<NAME>>/
description: >
  Two pumps in parallel, both fed by one power supply. Replace with your system.
time_unit: h                     # every time is in hours and every rate is per hour
components:
  - name: pump
    count: 2                     # identical units: states count how many have failed
    requires: [power]            # inoperative (standing still) while the power is down
    modes:
      - {name: failed, mtbf: 5000, repair_rate: 0.05}    # repaired in 20 h on average
  - name: power
    modes:
      - {name: failed, rate: 1.0e-5, repair_rate: 0.5}   # give rate or mtbf, not both
# cascades:                      # failures that cause others at the same instant
#   - {on: power.failed, then: [pump.failed], probability: 0.1}
state_space:
  max_events: 3                  # states past three failure events go to 'truncated'
mission:
  times: [24, 720, 8760]         # report times: a day, a month, a year
  intervals:                     # expected availability EA over one year
    - {name: year, duration: 8760, metric: flow_pct, at_least: 50}
behavior:
<<BEHAVIOR>>
classes:                         # worst first: the first class whose rule holds wins
  - name: system_loss
    description: less than a quarter of the demand
    when: {metric: flow_pct, below: 25}
  - name: degraded
    description: some demand, not all of it
    when: {metric: flow_pct, below: 100}
  - name: operational            # the last class may omit 'when': the default class
# study:                         # for `markovsys study <<NAME>>.yaml`: sensitivities
#   metric: flow_pct
#   periods: [720, 8760]
<<STUDY>>"""

_TABLE_BEHAVIOR = """\
  model: table                   # the metrics of each state, written here
  options:
    states:                      # labels as `markovsys states` prints them
      nominal: {flow_pct: 100}
      pump.failed: {flow_pct: 50}
    default: {flow_pct: 0}       # every other state: both pumps down, or no power"""

_TABLE_STUDY = """\
#   loss_class: system_loss
"""

_PYTHON_BEHAVIOR = """\
  model: <<MODULE>>:<<CLASS>>    # the class <<CLASS>> in <<MODULE>>.py beside this spec
  timeout_s: 10                  # per evaluation, in seconds
  design:
    pump_capacity_pct: 60        # flow of one pump, in % of the demand (default 50)"""

_PYTHON_STUDY = """\
#   variables:                   # one run per state for baseline, low and high
#     pump_capacity_pct: {low: 50, baseline: 60, high: 70, label: "pump capacity [%]"}
"""

_MODEL = '''\
"""Behavioural model of <<NAME>>, a starter written by ``markovsys init``.

markovsys calls :meth:`<<CLASS>>.evaluate` once per state of the Markov chain (and once
per design of a study) and classifies the state by the metrics it returns. Replace the
physics with your own, and keep the contract (``modes``, ``metrics``,
``design_variables``) in step with the spec: ``markovsys validate`` holds the spec to it
before any run, so a misspelt mode or metric is an error, not a silent nominal state.

Results are cached by the model's name, ``version`` and code: any edit of this file
evaluates again. Change ``version`` when the results change for another reason (data).
"""

from markovsys import ModelMetric, ModelVariable


class <<CLASS>>:
    """Two pumps in parallel on one power supply: the flow delivered, in % of the demand.

    A pump runs unless it has failed or stands still for want of power (the spec says
    ``pump`` ``requires: [power]``, so markovsys passes ``pump.inoperative``: the working
    pumps made inoperative). The running pumps deliver ``pump_capacity_pct`` each, at
    most 100 % of the demand.
    """

    name = "<<NAME>>"
    version = "1"
    #: The failure modes the model understands (every mode of the spec must be here).
    modes = {
        "pump.failed": "a pump is broken",
        "pump.inoperative": "a working pump stands still: the power it requires is down",
        "power.failed": "the power supply is down",
    }
    #: The metrics it returns, with units and bounds.
    metrics = {"flow_pct": ModelMetric("%", 0.0, 100.0, "flow delivered, in % of the demand")}
    #: The design variables it reads, with defaults and valid ranges.
    design_variables = {
        "pump_capacity_pct": ModelVariable(50.0, "%", 0.0, 100.0,
                                           "flow of one pump, in % of the demand"),
    }
    #: The pumps the model is written for: the spec's ``count`` of ``pump``.
    pumps = 2

    def check_options(self, options, modes):
        """Refuse options and a spec the model cannot evaluate, before any run.

        Parameters
        ----------
        options : mapping
            ``behavior.options`` of the spec.
        modes : mapping of str to int
            Every mode key of the spec and the unit count of its component.

        Raises
        ------
        ValueError
            For any option (the model takes none) or a pump count it is not written for.
        """
        if options:
            raise ValueError(f"the model takes no options, got {sorted(options)}")
        if modes.get("pump.failed") != self.pumps:
            raise ValueError(f"the model is written for {self.pumps} pumps; the spec has "
                             f"{modes.get('pump.failed')}")

    def check_design(self, design):
        """Refuse a design the model cannot evaluate, before any run.

        Parameters
        ----------
        design : mapping
            ``behavior.design`` (or one design of a study); the declared ranges are
            checked by markovsys already.

        Raises
        ------
        ValueError
            If the pumps together cannot deliver the demand in the nominal state.
        """
        capacity = design.get("pump_capacity_pct", 50.0)
        if self.pumps * capacity < 100.0:
            raise ValueError(f"{self.pumps} pumps of {capacity} % cannot meet the demand")

    def evaluate(self, failed_modes, design, options):
        """The metrics of one state.

        Parameters
        ----------
        failed_modes : mapping of str to int
            Failed units per mode key (``{}`` is the nominal state) and
            ``pump.inoperative``: the working pumps without power.
        design : mapping
            The design, with the declared defaults filled in.
        options : mapping
            ``behavior.options``.

        Returns
        -------
        dict
            ``{"flow_pct": flow}``, a finite number per metric (or a
            ``markovsys.Evaluation`` with time series and a note).
        """
        down = failed_modes.get("pump.failed", 0) + failed_modes.get("pump.inoperative", 0)
        running = self.pumps - down
        return {"flow_pct": min(100.0, running * float(design["pump_capacity_pct"]))}

    def describe_design(self, design):
        """The properties of a design that do not depend on the state (``markovsys study``).

        Parameters
        ----------
        design : mapping
            The design, with the declared defaults filled in.

        Returns
        -------
        dict
            ``{name: finite number}``, the same names for every design.
        """
        return {"installed_capacity_pct": self.pumps * float(design["pump_capacity_pct"])}
'''


def starter_names(name: str) -> tuple[str, str]:
    """The module and class names of the Python starter model of the system ``name``.

    Examples
    --------
    >>> starter_names("demo"), starter_names("2pumps.v1")
    (('demo_model', 'DemoModel'), ('m2pumps_v1_model', 'System2pumpsV1Model'))
    """
    module = re.sub(r"[^0-9A-Za-z_]", "_", name) + "_model"
    if module[0].isdigit():
        module = "m" + module
    cls = "".join(p[:1].upper() + p[1:] for p in re.split(r"[^0-9A-Za-z]+", name)) + "Model"
    if cls[0].isdigit():
        cls = "System" + cls
    return module, cls


def _fill(text: str, name: str) -> str:
    module, cls = starter_names(name)
    return text.replace("<<NAME>>", name).replace("<<MODULE>>", module).replace("<<CLASS>>", cls)


def starter_spec(name: str, model: str = "table") -> str:
    """The text of the starter spec ``NAME.yaml`` for a ``table`` or ``python`` model."""
    python = model == "python"
    text = (_SPEC.replace("<<BEHAVIOR>>", _PYTHON_BEHAVIOR if python else _TABLE_BEHAVIOR)
            .replace("<<STUDY>>", _PYTHON_STUDY if python else _TABLE_STUDY))
    return _fill(text, name)


def starter_model(name: str) -> str:
    """The text of the starter model module ``NAME_model.py``."""
    return _fill(_MODEL, name)


def write_starter(name: str, model: str = "table", folder: str | os.PathLike = ".") -> list[str]:
    """Write a starter spec (and model) for the system ``name`` into ``folder``.

    Parameters
    ----------
    name : str
        The spec's ``name``: ASCII letters, digits, ``_``, ``.`` and ``-``,
        starting with a letter or digit. The spec is ``NAME.yaml``.
    model : {"table", "python"}
        The ``table`` model (metrics in the spec) or a Python module beside it.
    folder : path-like
        Created if missing.

    Returns
    -------
    list of str
        The paths written, in order (``spec-v1.json`` is left out when an identical
        copy is already there).

    Raises
    ------
    SpecError
        For a name that is not a valid spec name or an unknown ``model``.
    MarkovsysError
        If a file to write exists (nothing is written then), or cannot be written.
    """
    if not _NAME.match(name):
        raise SpecError(f"{name!r} is not a valid spec name (ASCII letters, digits, '_', '.' "
                        "and '-', starting with a letter or digit)", key_path="name")
    if model not in STARTER_MODELS:
        raise SpecError(f"no starter model {model!r}; choose {' or '.join(STARTER_MODELS)}")
    folder = os.fspath(folder)
    here = os.path.normpath(folder) == os.curdir  # name the files as the user would: demo.yaml
    join = (lambda f: f) if here else (lambda f: os.path.join(folder, f))
    schema_text = json.dumps(spec_schema(), indent=2, ensure_ascii=False) + "\n"
    files = {join(f"{name}.yaml"): starter_spec(name, model)}
    if model == "python":
        files[join(starter_names(name)[0] + ".py")] = starter_model(name)
    schema_path = join(SCHEMA_FILE)
    if not (os.path.isfile(schema_path) and _read(schema_path) == schema_text):
        files[schema_path] = schema_text
    existing = [p for p in files if os.path.lexists(p)]
    if existing:
        verb = "exists" if len(existing) == 1 else "exist"
        raise MarkovsysError(f"{', '.join(existing)} already {verb}; init never overwrites a "
                             "file, so nothing was written (choose another NAME or --dir; "
                             f"refresh an old {SCHEMA_FILE} with `markovsys schema`)")
    try:
        os.makedirs(folder, exist_ok=True)
        for path, text in files.items():
            with open(path, "x", encoding="utf-8") as fh:
                fh.write(text)
    except OSError as exc:
        raise MarkovsysError(f"cannot write the starter: {exc}") from None
    return list(files)


def _read(path: str) -> str | None:
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read()
    except (OSError, UnicodeDecodeError):
        return None
