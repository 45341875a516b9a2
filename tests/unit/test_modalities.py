"""modalities: the one modality table agrees with the dataset format and names every setting once."""

import pytest

from auginsert import dataset, modalities


def test_the_table_reads_dataset_keys_and_labels_every_setting():
    assert set(modalities.LABELS) == set(modalities.NAMES) == set(modalities.MODALITIES)
    assert set(modalities.input_keys("full")) == set(dataset.OBS_SHAPES)
    for setting in modalities.NAMES:
        keys = modalities.input_keys(setting)
        assert keys and set(keys) <= set(dataset.OBS_SHAPES)
    assert modalities.wildcard().split("|") == list(modalities.NAMES)


def test_an_unknown_setting_names_the_key():
    with pytest.raises(ValueError, match=r"train.modalities must be one of full, .*, got 'no_sight'"):
        modalities.check("no_sight", "train.modalities")
