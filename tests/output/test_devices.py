"""Device profiles: every shipped profile loads; a user's profile gets one clear message per bad field."""

import os
import tomllib

import pytest

from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.output.devices import PROFILE_DIR, DeviceError, device_names, load_device, parse_device

REQUIRED = {"hp7475a", "hp7550a", "hp7440a", "hpgl2", "roland_dxy"}


def test_shipped_profiles_load_with_their_units_and_papers():
    assert REQUIRED <= set(device_names())
    for name in device_names():
        d = load_device(name)
        assert d.pens >= 1 and d.papers and d.paper() in d.papers.values()
    assert abs(load_device("hp7475a").units_per_mm - 1021 / 25.4) < 1e-5
    assert load_device("hpgl2").units_per_mm == 40.0
    assert set(load_device("hp7475a").papers) == {"A4", "A3", "A", "B"}


def _good():
    with open(os.path.join(PROFILE_DIR, "hp7475a.toml"), "rb") as fh:
        return tomllib.load(fh)


@pytest.mark.parametrize("path,value,words", [
    (("units_per_mm",), -3, "units_per_mm must be a positive number"),
    (("pens",), 0, "pens must be an integer 1..256"),
    (("language",), "HPGL", "language must be 'HP-GL' or 'HP-GL/2'"),
    (("rotation",), 45, "rotation must be 0, 90, 180 or 270"),
    (("speed", "pen_lift_s"), "fast", "speed.pen_lift_s must be a number >= 0"),
    (("serial", "handshake"), "dtr", "serial.handshake must be one of query"),
    (("paper", "A4", "x"), [100, 0], "paper.A4.x must be [min, max]"),
    (("speeed",), 1, "unknown field 'speeed'"),
    (("default_paper",), "A0", "default_paper 'A0' is not one of"),
])
def test_each_bad_field_has_its_own_message(path, value, words):
    data = _good()
    t = data
    for k in path[:-1]:
        t = t[k]
    t[path[-1]] = value
    with pytest.raises(DeviceError) as e:
        parse_device(data, "mine.toml")
    assert any(words in p for p in e.value.problems), e.value.problems
    assert "\n" not in str(e.value) and str(e.value).startswith("mine.toml: ")


def test_several_bad_fields_are_all_reported():
    data = _good()
    data["pens"] = -1
    del data["speed"]["pen_up_cm_s"]
    with pytest.raises(DeviceError) as e:
        parse_device(data, "mine.toml")
    assert len(e.value.problems) == 2


def test_unknown_device_and_bad_toml_name_what_to_do(tmp_path):
    with pytest.raises(InputError, match="unknown device 'hp1234'; use one of: .*hp7475a"):
        load_device("hp1234")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(InputError, match="bad.toml: not valid TOML"):
        load_device(str(bad))
