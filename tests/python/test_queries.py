"""The queries over arrays of points: surface height, velocity and pressure
at many points in one call, against what the fluid's set-up says they are."""

import numpy as np
import pytest

import flotsam

R = 0.02
# A rest lattice's top: the top particles' centres plus r (fluid_query.h:
# surfaceHeight is within 0.1 r of it on a rest lattice).
HEIGHT_TOLERANCE = 0.1 * R


def world_with_block(velocity=(0.0, 0.0, 0.0)):
    w = flotsam.FluidWorld(flotsam.FluidDef(R), threads=1)
    # 0.6 x 0.2 x 0.6 m: 15 x 5 x 15 particles, the top ones at y = 0.18.
    assert w.add_block([0, 0, 0], [0.6, 0.2, 0.6], velocity=velocity) == 15 * 5 * 15
    return w


def test_surface_height_of_a_rest_lattice_over_a_grid_of_columns():
    w = world_with_block()
    # Columns 4r and more from the block's sides, where the fluid is whole.
    xs, zs = np.meshgrid(np.linspace(0.1, 0.5, 7), np.linspace(0.1, 0.5, 5))
    at = np.stack([xs, np.zeros_like(xs), zs], axis=-1)
    heights = w.surface_height(at)
    assert heights.shape == (5, 7)
    np.testing.assert_allclose(heights, 0.2, atol=HEIGHT_TOLERANCE)
    # One call over many points answers as one call per point.
    single = [w.surface_height(p) for p in at.reshape(-1, 3)]
    np.testing.assert_array_equal(heights.reshape(-1), np.array(single).reshape(-1))
    # No water in a column beside the block.
    assert np.isnan(w.surface_height([1.0, 0.0, 1.0]))
    np.testing.assert_allclose(w.water_top(at), 0.2, atol=1e-6)


def test_velocity_of_a_uniform_flow_is_exact_and_nan_where_there_is_no_fluid():
    w = world_with_block(velocity=(1.0, -2.0, 0.5))
    at = np.array([[0.3, 0.1, 0.3], [0.05, 0.05, 0.05], [0.3, 0.21, 0.3], [2.0, 2.0, 2.0]])
    v = w.velocity_at(at)
    assert v.shape == (4, 3)
    # The Shepard mean of a uniform field is the field (to rounding).
    np.testing.assert_allclose(v[:3], np.tile([1.0, -2.0, 0.5], (3, 1)), rtol=1e-5)
    assert np.isnan(v[3]).all()


def test_pressure_at_grows_with_depth_and_answers_per_point():
    w = flotsam.FluidWorld(flotsam.FluidDef(R), threads=2)
    w.add_walls([0, 0, 0], [0.2, 0.4, 0.2])
    w.add_block([0, 0, 0], [0.2, 0.4, 0.2])
    w.advance(0.05)
    depth = np.linspace(0.05, 0.35, 7)
    at = np.stack([np.full(7, 0.1), 0.4 - depth, np.full(7, 0.1)], axis=1)
    p = w.pressure_at(at)
    assert (np.diff(p) > 0).all()
    np.testing.assert_array_equal(p, [w.pressure_at(x) for x in at])
    assert np.isnan(w.pressure_at([0.1, 1.0, 0.1]))


def test_averaged_pressures_are_each_particles_mean_over_its_steps():
    # Truth: the same mean taken here from pressures() after each step, by
    # particle id (the core reorders its slots).
    w = flotsam.FluidWorld(flotsam.FluidDef(R), threads=1)
    w.add_walls([0, 0, 0], [0.2, 0.4, 0.2])
    w.add_block([0, 0, 0], [0.2, 0.3, 0.2])
    w.advance(0.05)
    np.testing.assert_array_equal(w.averaged_pressures(), w.pressures())
    w.start_pressure_average()
    total = np.zeros(len(w.pressures()))
    time = 0.0
    for _ in range(12):
        dt = w.step()["dt"]
        order = np.argsort(w.ids())
        total += dt * np.asarray(w.pressures())[order]
        time += dt
    mean = w.averaged_pressures()[np.argsort(w.ids())]
    np.testing.assert_allclose(mean, total / time, rtol=1e-4, atol=1e-3 * total.max() / time)
    at = [0.1, 0.1, 0.1]
    assert w.pressure_at(at, averaged=True) != w.pressure_at(at)
