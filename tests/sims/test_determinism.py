import numpy as np

from sims.simulation import Simulation
from sims.world_file import load_world


def run(seed: int) -> list[dict]:
    world = load_world("fgh3")
    sim = Simulation(world, seed=seed, rates={"laser": 10, "sonar": 5, "camera": 2})
    out = []
    for k in range(240):
        out.append(sim.step(0.4, 0.2 * np.sin(k / 30)))
    return out


def same(a: list[dict], b: list[dict]) -> bool:
    if [sorted(r) for r in a] != [sorted(r) for r in b]:
        return False
    return all(
        np.array_equal(np.asarray(x[k]), np.asarray(y[k]))
        for x, y in zip(a, b, strict=True)
        for k in x
    )


def test_a_seeded_run_repeats_to_the_bit():
    assert same(run(11), run(11))


def test_another_seed_gives_other_noise():
    assert not same(run(11), run(12))


def test_readings_come_at_their_rates():
    world = load_world("fgh3")
    sim = Simulation(
        world, seed=1, rates={"laser": 10, "sonar": 5, "camera": 0, "pose": 30, "odom": 3}
    )
    counts: dict[str, int] = {}
    for _ in range(90):  # 3 s at 30 Hz
        for key in sim.step(0.0, 0.0):
            counts[key] = counts.get(key, 0) + 1
    assert counts["laser"] == 30 and counts["sonar"] == 15 and counts["pose"] == 90
    assert counts["odom"] == 9 and "camera" not in counts
