"""The bindings' ABI check: every shim in tests/bindings/ publishes the
lengths of its flat arrays, every Python half agrees with them, and a
disagreement fails loudly instead of misreading memory."""
from pathlib import Path

import pytest

import bindings
from bindings import balance, estimator, fbd, fwapp, gait, walk, zmp_comp

HERE = Path(__file__).resolve().parent / "bindings"


def test_every_shim_publishes_its_abi():
    shims = sorted(HERE.glob("*_shim.c"))
    assert len(shims) == 8
    for path in shims:
        assert "SHIM_ABI(" in path.read_text(), f"{path.name} exports no PREFIX_abi"


@pytest.mark.parametrize("load", [fwapp.lib, fbd.lib, walk.lib, balance.lib, gait._lib, estimator._lib,
                                  zmp_comp.lib], ids=lambda f: f.__module__.split(".")[-1])
def test_each_python_half_agrees_with_its_shim(built, load):
    load()      # raises AbiMismatch otherwise


def test_a_length_that_disagrees_is_refused(built):
    with pytest.raises(bindings.AbiMismatch, match=r"walk_shim: .*out: Python 44, C 38"):
        bindings.check_abi(bindings.lib(), "walk_shim", {"out": 44})


def test_a_name_the_shim_does_not_know_is_refused(built):
    with pytest.raises(bindings.AbiMismatch, match=r"nonesuch: Python 3, C -1 \(unknown to C\)"):
        bindings.check_abi(bindings.lib(), "fbd_shim", {"nonesuch": 3})


def test_the_marshaller_refuses_a_wrong_count():
    with pytest.raises(ValueError, match="expected 9 values, got 8"):
        bindings.floats(range(8), 9)
    with pytest.raises(ValueError, match="expected 2 values, got 3"):
        bindings.ints([0, 1, 2], 2)
