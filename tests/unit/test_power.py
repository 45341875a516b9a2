"""scripts/power.py: variance components, the config's design and its measured components."""

import importlib.util
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
SPEC = importlib.util.spec_from_file_location("power", ROOT / "scripts/power.py")
power = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(power)
TWO_SEEDS = ROOT / "docs/measurements/power/keyboard_1500_avx2_2seeds_success.csv"


def test_the_variance_table_has_every_component_of_the_five_findings():
    variance = power.variance_table(power.load(TWO_SEEDS))
    assert set(variance["finding"]) == {"1 canonical high", "2 grasp hardest", "3 base shrinks grasp drop",
                                        "4 grasp rises with k", "6 no vision comparable"}  # fmt: skip
    assert len(variance) == 11 and (variance["draws"] == 2).all()
    assert np.allclose(variance["tau"] ** 2, np.maximum(variance["sd"] ** 2 - variance["within_sd"] ** 2, 0))
    canonical = variance.set_index("component").loc["canonical - 0.8"]
    assert abs(canonical.effect - 0.15) < 1e-9  # 19 of 20 on both seeds


def test_the_design_is_read_from_the_config_and_predicts_more_with_more_seeds():
    seeds, episodes = power.config_design("laptop")
    assert episodes == 20 and seeds[power.NONE] == seeds[power.BASE] == 6 and seeds[power.K3] == 3
    assert seeds["none/k0/no_touch"] == 2 and sum(seeds.values()) == 31
    variance = power.variance_table(power.load(TWO_SEEDS))
    table = power.design_table(variance, {"config": (seeds, episodes), **dict(list(power.DESIGNS.items())[:1])})
    config, two = table.iloc[0], table.iloc[1]
    assert two["design"].startswith("today") and two["1 canonical high"] < 0.05 < 0.5 < config["1 canonical high"]
    assert power.hours(seeds, episodes, 1500) > power.hours(power.designs(2, 2), 20, 1500)


def test_a_run_of_the_design_is_set_beside_the_prediction():
    variance = power.variance_table(power.load(TWO_SEEDS))
    predicted = power.component_table(variance, power.config_design("laptop"))
    measured = power.measured_table(predicted, power.load(ROOT / "docs/results/success.csv"))
    assert len(measured) == len(predicted) and set(measured["holds"]) <= {"yes", "no"}
    assert (measured.loc[measured["component"] == "canonical - 0.8", "seeds"] == 6).all()
