"""The Broyden navigator's course gate."""

import pytest

from geomagnav.navigators.broyden import CourseGate


def test_course_gate_holds_then_follows():
    gate = CourseGate(smoothing=0.5, gate_deg=30.0, max_hold=3)
    assert gate(100.0) == 100.0
    assert gate(110.0) == pytest.approx(105.0)
    assert gate(250.0) == pytest.approx(105.0) and gate.held == 1  # jump: hold course
    assert gate(250.0) == pytest.approx(105.0)
    assert gate(250.0) == pytest.approx(250.0) and gate.held == 0  # persistent: follow


@pytest.mark.parametrize("components, message", [(("D", "Q"), r"unknown element\(s\) \['Q'\]"),
                                                 (("D",), "two or more different elements"),
                                                 (("D", "D"), "two or more different elements")])
def test_components_are_checked_when_the_file_loads(components, message):
    from pydantic import ValidationError

    from geomagnav.navigators.broyden import BroydenParams

    with pytest.raises(ValidationError, match=message):
        BroydenParams(components=components)
    assert BroydenParams(components=("Bx", "By", "Bz", "D", "I")).components == ("Bx", "By", "Bz", "D", "I")
