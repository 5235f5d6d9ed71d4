"""A recorded ``efficientgrasp`` trial shows why the network chose what it chose: the stage-1 point scores as
colours on the cloud it scored, the proposed sets as lines (read back from the .rrd)."""

import numpy as np
import pytest
from conftest import write_suite
from test_recordings import read_rrd


@pytest.mark.mujoco
def test_a_recorded_efficientgrasp_trial_holds_the_stage1_scores_and_the_proposed_sets(tmp_path, one_torch_thread):
    from egbench.config.suite import load_suite
    from egbench.registry import Registry
    from egbench.results.runner import run_suite
    from egbench.results.store import ResultStore

    suite = write_suite(
        tmp_path / "s.yaml",
        grippers=["barrett_bh8_280"],
        generators=["efficientgrasp"],
        object_sets=[{"name": "primitives", "count": 1}],
        trials_per_object=1,
        workers=1,
    )
    out = tmp_path / "out"
    run_suite(load_suite(suite), out, Registry.default(), record=True)
    store = ResultStore(out, create=False)
    (row,) = store.rows()
    store.close()
    assert row["recording"], row
    rrd = read_rrd(out / row["recording"])
    scored = np.array(rrd.static("/world/object/cloud/scores", "Points3D:positions"))
    scores = np.array(rrd.static("/world/object/cloud/scores", "scores"))
    colours = rrd.static("/world/object/cloud/scores", "Points3D:colors")
    cloud = np.array(rrd.static("/world/object/cloud", "Points3D:positions"))
    # one score per point the network saw: the observed cloud completed by its mirror image (the default), as many
    # points as observed, part of them observed ones
    assert len(scores) == len(scored) == len(cloud) == len(colours)
    observed = np.linalg.norm(scored[:, None] - cloud[None], axis=2).min(axis=1) < 1e-6
    assert 0.25 < observed.mean() < 1
    assert rrd.static("/world/object/cloud/scores", "label") == ["stage-1 score"]
    assert ((scores >= 0) & (scores <= 1)).all() and scores.std() > 0
    # coloured from the lowest score (dark purple) to the highest (yellow)
    rgba = [((c >> 24) & 255, (c >> 16) & 255, (c >> 8) & 255) for c in colours]
    assert rgba[int(scores.argmax())] == (253, 231, 37) and rgba[int(scores.argmin())] == (68, 1, 84)
    # the proposed sets as closed lines through cloud points, one vertex per finger
    strips = rrd.static("/world/object/contacts/proposed", "LineStrips3D:strips")
    assert strips and all(len(s) == 4 for s in strips)
    vertices = np.array([v for s in strips for v in s])
    assert np.linalg.norm(vertices[:, None] - scored[None], axis=2).min(axis=1).max() < 1e-6
    (text,) = rrd.static("/summary", "TextDocument:text")
    assert "stage-1 score per point" in text


def test_only_proposals_carry_point_scores():
    from egbench.interfaces import ContactSet, PointScores, Proposals, point_scores_of

    s = ContactSet(np.zeros((2, 3)), np.ones((2, 3)), 1.0)
    scores = PointScores(np.zeros((5, 3)), np.arange(5.0))
    assert point_scores_of([s]) is None and point_scores_of(Proposals([s])) is None
    proposals = Proposals([s], point_scores=scores)
    assert point_scores_of(proposals) is scores and proposals == [s] and proposals[0] is s
