"""The config loader: every problem is one line naming the file, the key and the reason."""

from pathlib import Path

import pytest

from legs.config import LegsConfig
from twin.config import load
from twin.errors import InputError

REPO = Path(__file__).resolve().parents[2]


def _write(tmp_path, text):
    p = tmp_path / "legs.yaml"
    p.write_text(text)
    return p


def _edited(tmp_path, old, new):
    text = (REPO / "configs" / "legs.yaml").read_text()
    assert old in text
    return _write(tmp_path, text.replace(old, new, 1))


def test_default_config_loads(legs_cfg):
    assert legs_cfg.sim.frame_skip == 50


@pytest.mark.parametrize(
    ("old", "new", "key", "reason"),
    [
        ("  link_length_m: 0.27", "  link_lenght_m: 0.27", "model.link_lenght_m", "unknown key"),
        ("  link_length_m: 0.27", "  link_length_m: long", "model.link_length_m", "number"),
        ("  link_length_m: 0.27", "  link_length_m: -0.27", "model.link_length_m", "greater"),
        ("  policy_dt_s: 0.05", "  policy_dt_s: 0.0525", "sim.policy_dt_s", "integer multiple"),
        ("  observation: paper  ", "  observation: pixels  ", "env.observation", "paper"),
        ("  servo_mass_kg: 0.0415", "  servo_mass_kg: 0.05", "model.shin_link_mass_kg", "leg_unit"),
        ("  b: 0.3", "  b: -0.4", "env.body_motion.b", "greater than a"),
        ("  window_m: [5.0, 10.0]", "  window_m: [5.0, 1.0]", "eval.window_m", "start < end"),
    ],
)
def test_bad_values_name_file_key_and_reason(tmp_path, old, new, key, reason):
    path = _edited(tmp_path, old, new)
    with pytest.raises(InputError) as exc:
        load(path, LegsConfig)
    msg = str(exc.value)
    assert "\n" not in msg
    assert str(path) in msg and key in msg and reason in msg


def test_missing_file_and_bad_yaml(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load(tmp_path / "nope.yaml", LegsConfig)
    with pytest.raises(InputError, match=r"legs.yaml:\d+: invalid YAML"):
        load(_write(tmp_path, "model:\n  a: [1, 2\n"), LegsConfig)
    with pytest.raises(InputError, match="mapping"):
        load(_write(tmp_path, "- 1\n- 2\n"), LegsConfig)


def test_a_file_with_a_base_is_its_base_with_its_own_keys_over_it(tmp_path):
    from twin.config import read_yaml

    (tmp_path / "a.yaml").write_text("x: 1\nservo: {kp: 56, lag: 0.005}\nlist: [1, 2]\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\nservo: {kp: 10}\nlist: [3]\n")
    (tmp_path / "c.yaml").write_text("base: b.yaml\ny: 2\n")
    assert read_yaml(tmp_path / "c.yaml") == {
        "x": 1,
        "servo": {"kp": 10, "lag": 0.005},  # mappings merge key by key
        "list": [3],  # anything else replaces
        "y": 2,
    }


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("base: b.yaml\n", "includes itself"),  # b names a, a names b
        ("base: [a.yaml]\n", "must be a file name"),
        ("base: none.yaml\n", "config file not found"),
    ],
)
def test_a_bad_base_is_one_line_naming_the_file(tmp_path, text, reason):
    from twin.config import read_yaml

    (tmp_path / "a.yaml").write_text(text)
    (tmp_path / "b.yaml").write_text("base: a.yaml\n")
    with pytest.raises(InputError) as err:
        read_yaml(tmp_path / "a.yaml")
    line = str(err.value)
    assert reason in line and ".yaml" in line and "\n" not in line
