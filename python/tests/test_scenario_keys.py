"""Scenario keys through the Python API follow the CLI's rule: a key given where it has no
effect (its row's condition in the key tables, `seqalloc keys`) raises ValueError."""
import pytest

import seqalloc


def test_a_key_without_an_effect_raises(case1):
    # loss_model stayed none: the loss rate silently did nothing.
    with pytest.raises(ValueError, match="loss_rate: has no effect here; it applies only when "
                                         "comm != ideal and loss_model != none"):
        case1.with_(comm="chain", loss_rate=0.1)
    with pytest.raises(ValueError, match="loss_model: has no effect"):
        case1.with_(loss_model="bernoulli")
    with pytest.raises(ValueError, match="repair: has no effect"):
        seqalloc.Scenario(repair=50)
    # A key given earlier keeps being given: with_ sets every override again.
    lossy = case1.with_(comm="chain", loss_model="bernoulli", loss_rate=0.1)
    with pytest.raises(ValueError, match="loss_model: has no effect"):
        lossy.with_(comm="ideal")


def test_a_key_with_its_effect_is_taken(case1):
    sc = case1.with_(comm="chain", loss_model="bernoulli", loss_rate=0.1)
    assert dict(sc.params())["loss_rate"] == "0.1"
    assert case1.with_(mtbf=400, repair=50).hash != case1.with_(mtbf=400).hash


def test_a_file_key_without_an_effect_raises(tmp_path):
    path = tmp_path / "lossy.ini"
    path.write_text("comm = chain\nloss_rate = 0.1\n")
    with pytest.raises(ValueError, match="loss_rate: has no effect"):
        seqalloc.Scenario.from_file(path)
    # The overrides lie over the file: with a loss model its loss rate acts.
    sc = seqalloc.Scenario.from_file(path, loss_model="bernoulli")
    assert dict(sc.params())["loss_rate"] == "0.1"
