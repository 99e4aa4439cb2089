"""idmp.Config: keys and defaults come from the C++ structs; dict/JSON round trips; error messages."""
import copy
import json

import pytest

import idmp


def test_defaults_match_cxx_json():
    # _default_config_json is MapperConfig{} rendered by the C++ io/config_json writer (what `idmp config`
    # prints): the bindings must neither add, drop nor change a key.
    assert idmp.Config().to_dict() == json.loads(idmp._default_config_json())


def test_every_key_is_an_attribute():
    cfg = idmp.Config()
    d = cfg.to_dict()
    for k, v in d.items():
        if k != "field":
            assert getattr(cfg, k) == v
    for k, v in d["field"].items():
        assert getattr(cfg.field, k) == v
    assert len(cfg.keys()) == len(d) - 1 + len(d["field"])


def test_setters_and_live_field_view():
    cfg = idmp.Config()
    cfg.eta_dyn_m = 0.03
    cfg.pixel_stride = 3
    cfg.cull = "embree"
    cfg.field.noise_var = 0.05
    cfg.field.kernel = "matern32"
    d = cfg.to_dict()
    assert d["eta_dyn_m"] == 0.03 and d["pixel_stride"] == 3 and d["cull"] == "embree"
    assert d["field"]["noise_var"] == 0.05 and d["field"]["kernel"] == "matern32"
    assert idmp.Config.from_dict(d) == cfg
    assert idmp.Config(**d) == cfg


def test_wrong_types_and_values():
    cfg = idmp.Config()
    with pytest.raises(TypeError, match="pixel_stride"):
        cfg.pixel_stride = 1.5
    with pytest.raises(TypeError, match="noise_var"):
        cfg.field.noise_var = "small"
    with pytest.raises(TypeError):
        cfg.field.noise_var = True
    with pytest.raises(ValueError, match="kernel"):
        cfg.field.kernel = "gaussian"
    cfg.field.length_scale_m = -1.0
    with pytest.raises(ValueError, match="length_scale_m"):
        cfg.validate()
    with pytest.raises(ValueError, match="length_scale_m"):
        idmp.Mapper(cfg)


def test_unknown_key_names_it():
    with pytest.raises(ValueError, match="'field.lenght_scale_m'"):
        idmp.Config.from_dict({"field": {"lenght_scale_m": 0.1}})
    with pytest.raises(ValueError, match="'eta_fuse'"):
        idmp.Config.from_dict({"eta_fuse": 0.1})
    with pytest.raises(ValueError, match="'bogus'"):
        idmp.Config(bogus=1)
    with pytest.raises(ValueError, match="bogus"):
        idmp.Config.from_json('{"bogus": 1}', "mine.json")
    with pytest.raises(AttributeError):
        idmp.Config().bogus = 1


def test_at_resolution_scales_derived_lengths():
    base = idmp.Config()
    c = base.at_resolution(2 * base.field.resolution_m)
    assert c.field.resolution_m == pytest.approx(2 * base.field.resolution_m)
    for k in ("length_scale_m", "leaf_size_m", "margin_m", "min_spacing_m"):
        assert getattr(c.field, k) == pytest.approx(2 * getattr(base.field, k))
    for k in ("eta_fuse_m", "eta_dyn_m", "visibility_margin_m", "insert_tangent_radius_m"):
        assert getattr(c, k) == pytest.approx(2 * getattr(base, k))
    assert c.field.noise_var == base.field.noise_var
    with pytest.raises(ValueError):
        base.at_resolution(0.0)


def test_json_round_trip_and_copy():
    c = idmp.Config().at_resolution(0.05)
    c.fuse_max_observations = 4
    assert idmp.Config.from_json(c.to_json()) == c
    assert json.loads(c.to_json(-1)) == c.to_dict()
    d = copy.deepcopy(c)
    d.field.noise_var = 0.2
    assert c.field.noise_var != 0.2
    assert "Config(" in repr(c)


def test_field_config_standalone():
    f = idmp.FieldConfig()
    assert f.to_dict() == json.loads(idmp._default_config_json())["field"]
    assert idmp.FieldConfig.from_dict(f.to_dict()) == f
    with pytest.raises(ValueError, match="'nope'"):
        idmp.FieldConfig.from_dict({"nope": 1})


def test_lengths_outside_sane_bounds_name_the_key():
    # Issue 14 items 2 and 3: these ran (or hung) instead of being refused.
    for field, value in (("resolution_m", 1e9), ("resolution_m", 1e-9), ("leaf_size_m", 5.0), ("margin_m", 1e6)):
        with pytest.raises(ValueError, match=field):
            idmp.Config.from_dict({"field": {field: value}})
    with pytest.raises(ValueError, match="eta_dyn_m"):
        idmp.Config.from_dict({"eta_dyn_m": 100.0})
    with pytest.raises(ValueError, match="resolution"):
        idmp.Config().at_resolution(1e9)
