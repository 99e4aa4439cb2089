"""help(idmp.X) must tell a first-time user the units and frames: the key docstrings name metres and the
world frame, and the query docs of all three map types are the same text."""
import re

import idmp
import pytest

METRES = re.compile(r"\bmetres\b|\(m\)|\bm\b|_m\b")
WORLD = re.compile(r"world|_W\b")


def doc(obj):
    text = obj.__doc__ or ""
    assert text.strip(), f"{obj!r} has no docstring"
    return text


@pytest.mark.parametrize("obj", [idmp.Mapper, idmp.DistanceField, idmp.Snapshot,
                                 idmp.Mapper.query, idmp.DistanceField.query, idmp.Snapshot.query,
                                 idmp.Mapper.query_signed, idmp.Mapper.update, idmp.Mapper.training_points])
def test_key_docstrings_name_metres_and_world_frame(obj):
    text = doc(obj)
    assert METRES.search(text), f"no unit (metres) in the docstring of {obj!r}:\n{text}"
    assert WORLD.search(text), f"no frame (world / _W) in the docstring of {obj!r}:\n{text}"


def test_config_docstrings_explain_unit_suffixes():
    for cls in (idmp.Config, idmp.FieldConfig):
        text = doc(cls)
        assert "_m metres" in text, text
        assert "_s seconds" in text and "_rad radians" in text, text


def test_every_config_key_documents_type_and_default():
    for key in idmp.FieldConfig().keys():
        text = doc(getattr(idmp.FieldConfig, key))
        assert "default" in text, (key, text)


def test_query_docs_are_one_text_with_the_gradient_frame():
    marker = "points: float64 (N,3), metres"
    texts = [doc(c.query) for c in (idmp.Mapper, idmp.DistanceField, idmp.Snapshot)]
    assert all(marker in t for t in texts), texts
    # pybind11 prepends its own signature line (which differs by class); from the marker on, one text.
    assert len({t[t.index(marker):] for t in texts}) == 1, texts
    assert "gradient: d distance / d points_W in the world frame" in texts[0]


def test_help_shows_units_and_frames():
    text = idmp.Mapper.__doc__ + "".join(doc(getattr(idmp.Mapper, n)) for n in ("query", "update"))
    assert "metres" in text and "world frame" in text and "T_W_C" in text


@pytest.mark.skipif(not hasattr(idmp, "plan"), reason="built without libplan")
def test_plan_docstrings_name_units_and_frames():
    text = doc(idmp.plan.Robot)
    assert "radians" in text and "metres" in text and "world frame" in text
    assert "radians" in doc(idmp.plan.plan)
    assert "metres" in doc(idmp.plan.clearance)
    assert "world" in doc(idmp.plan)
