"""Initial conditions (issue 15 item 1): ``initial:`` velocities at t = 0 [m/s], validated like
the boundary conditions, carried by the specimen as ``v0`` and set by ``Solver.reset_state``;
their kinetic energy is booked as external work at t = 0, so the energy balance closes."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import scene as make_scene

from cbpd_taichi import schema
from cbpd_taichi.run import balance_error
from cbpd_taichi.simulation import Simulation
from cbpd_taichi.solver import Solver
from cbpd_taichi.specimen import SceneError, build_specimen

RHO, H, DX = 2400.0, 0.001, 0.001  # helpers.BASE: kg/m^3, m, m (a 12 mm x 12 mm plate)


def _scene(initial, **over):
    sc = make_scene(**over)
    sc["initial"] = initial
    sc["time"]["t_end"] = 1e-5
    return schema.validate(sc, "test")


def test_a_free_plate_moves_rigidly_with_its_kinetic_energy():
    vx = 3.0
    sim = Simulation.from_scene(_scene([{"type": "velocity", "region": {"type": "all"}, "value": [vx, 0]}]))
    n = sim.spec.n
    mass = RHO * DX * DX * H * n  # every particle holds one cell dx^2 x h
    ke = 0.5 * mass * vx**2
    e0 = sim.energies()
    assert e0["kinetic"] == pytest.approx(ke, rel=1e-12)
    steps = 300
    sim.step(steps)
    e = sim.energies()
    assert e["kinetic"] == pytest.approx(ke, rel=0.01)
    assert abs(e["strain"]) < 1e-9 * ke  # a rigid translation strains nothing
    assert np.allclose(sim.velocities(), [vx, 0.0], rtol=1e-9, atol=1e-9 * vx)
    assert np.allclose(sim.displacements(), [vx * sim.t, 0.0], rtol=1e-9, atol=1e-12)
    assert sim.t == pytest.approx(steps * sim.dt)
    assert balance_error(e) < 1e-6  # the initial kinetic energy is booked as work at t = 0


def test_a_radial_velocity_points_away_from_the_centre():
    c, speed = (0.006, 0.006), 2.0
    region = {"type": "circle", "center": [0.006, 0.006], "radius": 0.0035}
    # safety 0.2: the velocity jump at the region's edge excites the lattice's highest modes, whose
    # velocity-Verlet energy error ~ (omega dt / 2)^2 is 6 % of the balance at the default 0.8
    sc = _scene([{"type": "radial_velocity", "region": region, "center": list(c), "value": speed}], time__safety=0.2)
    sim = Simulation.from_scene(sc)
    x = sim.spec.x
    r = np.hypot(x[:, 0] - c[0], x[:, 1] - c[1])
    inside = r <= 0.0035 * (1 + 1e-9)
    assert 10 < inside.sum() < len(x)
    v = sim.velocities()
    # |v| = speed along (x - c)/|x - c| inside (no particle sits on the centre here), zero outside
    assert (r[inside] > 0).all()
    expect = speed * (x[inside] - c) / r[inside, None]
    np.testing.assert_allclose(v[inside], expect, rtol=1e-12, atol=1e-12)
    assert not v[~inside].any()
    ke = sum(0.5 * RHO * DX * DX * H * speed**2 for _ in range(int(inside.sum())))
    assert sim.energies()["kinetic"] == pytest.approx(ke, rel=1e-12)
    sim.step(800)
    assert balance_error(sim.energies()) < 0.01  # 0.4 % measured; 100 % if the work were not booked


def test_later_entries_replace_earlier_ones_where_they_overlap():
    sc = _scene(
        [
            {"type": "velocity", "region": {"type": "all"}, "value": [1.0, 0.0]},
            {"type": "velocity", "region": {"type": "rectangle", "x": [0.006, None]}, "value": [0.0, -2.0]},
        ]
    )
    spec = build_specimen(sc)
    right = spec.x[:, 0] >= 0.006
    assert (spec.v0[right] == [0.0, -2.0]).all() and (spec.v0[~right] == [1.0, 0.0]).all()


def test_no_initial_means_at_rest():
    spec = build_specimen(schema.validate({**make_scene(), "time": {"t_end": 1e-5}}, "test"))
    assert spec.v0.shape == (spec.n, 2) and not spec.v0.any()


def test_a_region_that_selects_nothing_is_refused():
    sc = _scene([{"type": "radial_velocity", "region": {"type": "circle", "center": [1, 1], "radius": 0.001},
                 "center": [0, 0], "value": 5}])  # fmt: skip
    with pytest.raises(SceneError) as e:
        build_specimen(sc)
    assert e.value.key == "initial[0].region" and "selects no particle" in str(e.value)


@pytest.mark.parametrize(
    "entry, key, words",
    [
        ({"type": "velocity", "region": {"type": "all"}, "value": [1, 0], "components": ["x"]},
         "initial[0].components", ("unknown key", "Allowed here: region, value")),
        ({"type": "velocity", "region": {"type": "all"}, "value": 3}, "initial[0].value", ("list of 2",)),
        ({"type": "radial_velocity", "region": {"type": "all"}, "value": 3}, "initial[0].center", ("missing",)),
        ({"type": "spin", "region": {"type": "all"}}, "initial[0].type", ("radial_velocity",)),
        ({"type": "velocity", "region": {"type": "all"}, "value": ["3 mm", 0]}, "initial[0].value[0]", ("m/s",)),
    ],
)  # fmt: skip
def test_bad_initial_entries_are_refused(entry, key, words):
    with pytest.raises(schema.SceneFileError) as e:
        _scene([entry])
    assert e.value.key == key, str(e.value)
    for w in words:
        assert w in str(e.value), str(e.value)


def test_units_are_converted_and_kept_in_the_resolved_scene():
    sc = _scene([{"type": "velocity", "region": {"type": "all"}, "value": ["3000 mm/s", "0 m/s"]}])
    assert sc["initial"] == [{"type": "velocity", "region": {"type": "all"}, "value": [3.0, 0.0]}]
    assert schema.validate(yaml.safe_load(yaml.safe_dump(sc)), "config.yaml") == sc  # config.yaml round trip


def test_adr_refuses_initial_velocities():
    sc = make_scene()
    sc["initial"] = [{"type": "velocity", "region": {"type": "all"}, "value": [1, 0]}]
    sc["time"] = {"t_end": 1.0, "solver": "adr"}
    with pytest.raises(schema.SceneFileError) as e:
        schema.validate(sc, "test")
    assert e.value.key == "initial" and "adr" in str(e.value)


def test_a_resume_keeps_the_saved_velocities():
    sc = _scene([{"type": "radial_velocity", "region": {"type": "all"}, "center": [0.006, 0.006], "value": 4.0}])
    sim = Simulation.from_scene(sc)
    sim.step(50)
    state, v_saved = sim.solver.get_state(), sim.velocities()
    fresh = Solver(sim.spec, sim.dt)  # starts from v0 ...
    assert not np.array_equal(fresh.velocities(), v_saved)
    fresh.set_state(state)  # ... and the checkpoint's velocities replace it
    np.testing.assert_array_equal(fresh.velocities(), v_saved)
    assert fresh.energies()["external_work"] == sim.energies()["external_work"]


def test_the_fragmenting_ring_scene_is_valid():
    # the checkout's file (registry.available() reads an installed package's scenes when there is one)
    path = Path(__file__).resolve().parent.parent / "scenes" / "fragmenting_ring.yaml"
    sc = schema.load(path)
    ring = sc["geometry"]["shapes"][0]
    assert ring["type"] == "annulus" and sc["initial"][0]["type"] == "radial_velocity"
    assert math.isclose(sc["initial"][0]["center"][0], ring["center"][0])
