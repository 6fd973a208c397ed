"""What a cluster's workers get when they share no disk with the machine that plans the trials:
the model, world and robot files as bytes, unpacked once, read in place of the originals."""

from __future__ import annotations

import shutil
from pathlib import Path

from exemplar_fixture import route1_exemplar

from commands.harness.pool import Bundle
from commands.harness.trial import Policy, TrialSpec
from sequencer.learn.demonstration import read_exemplar, write_exemplar


def test_a_bundle_carries_the_model_and_the_world_file_to_a_disk_without_them(
    tmp_path: Path,
) -> None:
    model = tmp_path / "planner" / "model"
    model.mkdir(parents=True)
    write_exemplar(model, route1_exemplar())
    (model / "fsm.yaml").write_text("ima_fsm: 1\n")
    world = tmp_path / "planner" / "stretched.yaml"
    world.write_text("world: stretched\n")
    spec = TrialSpec(model / "fsm.yaml", str(world), "route1", policy=Policy.REPLAY, seed=4)
    bundle = Bundle.of([spec, spec])
    assert set(bundle.files) == {str(model / "fsm.yaml"), str(model / "exemplar.npz"), str(world)}
    shutil.rmtree(tmp_path / "planner")  # the worker's machine has none of it

    local = bundle.localise(spec, root=tmp_path / "worker")
    assert local.seed == 4 and local.robot == "scooter"  # a built-in name stays a name
    assert Path(local.fsm).read_text() == "ima_fsm: 1\n"
    assert Path(local.world).read_text() == "world: stretched\n"
    assert read_exemplar(local.model).tau == route1_exemplar().tau  # beside its FSM file
    again = bundle.localise(spec, root=tmp_path / "worker")  # unpacked once, found again
    assert again == local


def test_a_bundle_is_named_by_its_content() -> None:
    a, b = Bundle({"m/fsm.yaml": b"x"}), Bundle({"m/fsm.yaml": b"y"})
    assert a.digest != b.digest and a.digest == Bundle({"m/fsm.yaml": b"x"}).digest
