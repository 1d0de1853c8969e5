"""The King Air's built-aircraft cache is keyed on the simulators' versions (issue 28.2d)."""

from importlib import metadata

import pytest

pytest.importorskip("optvl")

from behavior.kingair import model as kingair  # noqa: E402


def test_an_upgraded_optvl_rebuilds_the_aircraft(tmp_path, monkeypatch):
    """A folder built with one optvl is not served to another: the aero runs again."""
    kingair._BUILT.clear()
    first = kingair.build_aircraft(None, tmp_path)
    assert kingair.build_aircraft(None, tmp_path) == first  # same versions: reused

    calls = []
    import behavior.kingair.aero as aero

    real_aero, real_version = aero.aero_data, metadata.version
    monkeypatch.setattr(aero, "aero_data", lambda *a: calls.append(a) or real_aero(*a))
    monkeypatch.setattr(metadata, "version",
                        lambda d: "99.0" if d == "optvl" else real_version(d))
    kingair._BUILT.clear()
    kingair.build_aircraft(None, tmp_path)
    assert len(calls) == 1
    kingair._BUILT.clear()


@pytest.mark.parametrize("dist", ["jsbsim", "optvl"])
def test_the_build_key_holds_each_simulator_version(dist, monkeypatch):
    before = kingair._upstream_fingerprint()
    real = metadata.version
    monkeypatch.setattr(metadata, "version", lambda d: "99.0" if d == dist else real(d))
    assert kingair._upstream_fingerprint() != before


def test_the_flights_of_a_built_design_do_not_rehash_the_code(tmp_path, monkeypatch):
    """Once a design is built in this process its later flights find the folder without
    hashing the discipline sources again (about 10 ms a flight, 2 CPU-s of a study)."""
    kingair._BUILT.clear()
    first = kingair.build_aircraft(None, tmp_path)
    calls = []
    real = kingair._upstream_fingerprint
    monkeypatch.setattr(kingair, "_upstream_fingerprint", lambda: calls.append(1) or real())
    assert kingair.build_aircraft(None, tmp_path) == first
    assert kingair.build_aircraft({}, tmp_path) == first
    assert calls == []
    kingair._BUILT.clear()  # a new process: the index is found through the fingerprint
    assert kingair.build_aircraft(None, tmp_path) == first
    assert len(calls) == 1
    kingair._BUILT.clear()


def test_the_robustness_table_is_read_once_per_version_of_the_file(tmp_path, monkeypatch):
    import json

    path = tmp_path / "robust.json"
    path.write_text(json.dumps({"fingerprint": kingair._upstream_fingerprint(), "fragile": {}}))
    reads = []
    real = kingair.json.loads
    monkeypatch.setattr(kingair.json, "loads", lambda text: reads.append(1) or real(text))
    assert kingair._robustness_table(path) == {}
    assert kingair._robustness_table(path) == {}
    assert len(reads) == 1
    path.write_text(json.dumps({"fingerprint": "other code", "fragile": {}}))
    assert kingair._robustness_table(path) is None
    assert len(reads) == 2
