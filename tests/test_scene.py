"""Ground truth, geometry and guarantees of the simulated scanner."""

import math
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from repro import raycast
from repro.camera import KINECT_V2, KinectV2Noise, depth_to_points, pixel_rays, project_points
from repro.primitives import ObjectPrimitive as OP, SurfacePrimitive as SP
from repro.scene import (SURFACES_PER_OBJECT, ObjectSpec, Renderer, SceneConfig, SceneError, exact_intersection, render_scan, sample_scene, simulate, single_object)

EXACT = SceneConfig(noise=KinectV2Noise(enabled=False))


def single(prim, extents, R=None, eye=(0.35, 0.0, 1.0)):
    """One object at the desk centre seen from ``eye`` (about 70 degrees from the desk)."""
    return single_object(prim, extents, R, eye=eye, target=(0, 0, 0))


@pytest.fixture(scope="module")
def renderer():
    with Renderer() as r:
        yield r


def surfaces(scan):
    lab = scan.labels
    m = lab["object_id"] == 0
    ids, counts = np.unique(lab["surface_id"][m], return_counts=True)
    prims = {int(i): set(np.unique(lab["surface_primitive"][lab["surface_id"] == i]).tolist()) for i in ids}
    return dict(zip(ids.tolist(), counts.tolist())), prims


def test_box_from_above_top_face_is_a_rectangle():
    scan = render_scan(single(OP.HEXAHEDRON, (0.2, 0.15, 0.08)), EXACT)
    counts, prims = surfaces(scan)
    top = 4  # +z face
    assert max(counts, key=counts.get) == top
    assert all(p == {SP.RECTANGLE} for p in prims.values())
    assert set(np.unique(scan.labels["object_primitive"][scan.labels["object_id"] == 0])) == {OP.HEXAHEDRON}


def test_standing_cylinder_top_is_disk_side_is_cylindrical():
    scan = render_scan(single(OP.CYLINDER, (0.12, 0.12, 0.15)), EXACT)
    counts, prims = surfaces(scan)
    assert set(counts) == {0, 1}           # side and top; the bottom stands on the desk
    assert prims[0] == {SP.CYLINDRICAL_SURFACE}
    assert prims[1] == {SP.DISK}
    assert min(counts.values()) > 300


def test_lying_cylinder_shows_its_side():
    R = Rotation.from_euler("y", 90, degrees=True).as_matrix()
    scan = render_scan(single(OP.CYLINDER, (0.12, 0.12, 0.2), R), EXACT)
    counts, prims = surfaces(scan)
    assert prims[0] == {SP.CYLINDRICAL_SURFACE}
    assert counts[0] == max(counts.values())


def test_sphere_is_one_spherical_cap():
    scan = render_scan(single(OP.SPHERE, (0.14,) * 3), EXACT)
    counts, prims = surfaces(scan)
    assert list(counts) == [0] and prims[0] == {SP.SPHERICAL_CAP}


def test_depth_to_points_round_trip():
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 4.0, (KINECT_V2.height, KINECT_V2.width))
    pts = depth_to_points(depth, KINECT_V2)
    uv = project_points(pts, KINECT_V2)
    v, u = np.mgrid[0:KINECT_V2.height, 0:KINECT_V2.width]
    np.testing.assert_allclose(uv[..., 0], u, atol=1e-9)
    np.testing.assert_allclose(uv[..., 1], v, atol=1e-9)
    np.testing.assert_allclose(pts[..., 2], depth)


def test_intrinsics_match_kinect_v2_field_of_view():
    h, v = KINECT_V2.fov_deg
    assert (KINECT_V2.width, KINECT_V2.height) == (512, 424)
    assert h == pytest.approx(70.6) and v == pytest.approx(60.0)


def _on_surface(spec, T_cw, p, face):
    """Distance of camera-frame points ``p`` from the labelled face of ``spec`` (metres)."""
    T = np.linalg.inv(T_cw @ spec.T_world_object)
    q = p @ T[:3, :3].T + T[:3, 3]
    e = np.asarray(spec.extents) / 2
    if spec.primitive == OP.SPHERE:
        return np.abs(np.linalg.norm(q, axis=1) - e[0])
    if spec.primitive == OP.CYLINDER:
        side = np.abs(np.hypot(q[:, 0], q[:, 1]) - e[0])
        cap = np.abs(np.abs(q[:, 2]) - e[2])
        return np.where(face == 0, side, cap)
    axis = face // 2
    return np.abs(np.abs(q[np.arange(len(q)), axis]) - e[axis])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noise_off_gives_exact_geometry(seed):
    scan = simulate(seed, EXACT)
    objs = [ObjectSpec.from_dict(d) for d in scan.meta["objects"]]
    T_cw = np.linalg.inv(scan.T_world_camera)
    lab = scan.labels
    for i, o in enumerate(objs):
        m = lab["object_id"] == i
        assert m.sum() > 50
        face = lab["surface_id"][m] - SURFACES_PER_OBJECT * i
        d = _on_surface(o, T_cw, scan.points[m].astype(np.float64), face)
        assert d.max() < 2e-5, (o.primitive, d.max())   # float32 storage of points
    desk = (lab["object_id"] < 0) & scan.valid
    pw = scan.points[desk].astype(np.float64) @ scan.T_world_camera[:3, :3].T + scan.T_world_camera[:3, 3]
    assert np.abs(pw[:, 2]).max() < 2e-5


def test_noise_on_is_close_but_not_exact():
    exact = simulate(4, EXACT)
    noisy = simulate(4, SceneConfig())
    both = exact.valid & noisy.valid
    dz = noisy.points[..., 2][both] - exact.points[..., 2][both]
    assert 0.5e-3 < dz.std() < 5e-3               # millimetres, as the Kinect V2 model says
    assert noisy.valid.sum() < exact.valid.sum()  # dropouts at edges and grazing angles


def test_same_seed_gives_bit_identical_scans():
    a, b = simulate(11), simulate(11)
    assert a.points.tobytes() == b.points.tobytes()
    for k in a.labels:
        assert np.array_equal(a.labels[k], b.labels[k])
    assert np.array_equal(a.rgb, b.rgb)
    c = simulate(12)
    assert not np.array_equal(np.nan_to_num(a.points), np.nan_to_num(c.points))


def _rect_boundary(poly, step=0.001):
    pts = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        n = max(2, int(np.linalg.norm(b - a) / step))
        pts.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    return np.concatenate(pts)


@pytest.mark.parametrize("seed", range(6))
def test_no_contact_no_occlusion_all_in_view(seed):
    cfg = SceneConfig()
    spec = sample_scene(np.random.default_rng(seed), cfg)
    assert len(spec.objects) == 10
    T_cw = np.linalg.inv(spec.T_world_camera)
    rays = pixel_rays(cfg.intrinsics).reshape(-1, 3)
    alone = []
    for o in spec.objects:
        t, _, _ = exact_intersection(o, T_cw, rays)
        hit = np.isfinite(t).reshape(cfg.intrinsics.height, cfg.intrinsics.width)
        assert hit.sum() > 0
        # entirely inside the image: nothing on the border rows/columns
        assert not (hit[0].any() or hit[-1].any() or hit[:, 0].any() or hit[:, -1].any())
        alone.append(hit)
    stack = np.stack(alone)
    assert stack.sum(0).max() == 1               # no pixel sees two objects: no occlusion
    # no contact: footprints (bounding rectangles on the desk) at least min_gap apart
    feet = []
    for o in spec.objects:
        c = o.corners_world()[:, :2]
        from scipy.spatial import ConvexHull
        feet.append(_rect_boundary(c[ConvexHull(c).vertices]))
    for i in range(len(feet)):
        for j in range(i + 1, len(feet)):
            d = np.linalg.norm(feet[i][:, None] - feet[j][None], axis=2).min()
            assert d >= cfg.min_gap - 2e-3


def test_objects_rest_on_the_desk():
    spec = sample_scene(np.random.default_rng(3))
    for o in spec.objects:
        assert o.corners_world()[:, 2].min() == pytest.approx(0.0, abs=1e-9)


def test_sizes_within_paper_range():
    cfg = SceneConfig()
    for seed in range(5):
        for o in sample_scene(np.random.default_rng(seed), cfg).objects:
            R = o.T_world_object[:3, :3]
            world_ext = np.abs(R) @ o.extents       # extents along world x, y, z
            height = world_ext[2]
            assert cfg.size_min[1] - 1e-9 <= height <= cfg.size_max[1] + 1e-9
            assert o.extents.min() >= min(cfg.size_min) - 1e-9
            assert o.extents.max() <= max(cfg.size_max) + 1e-9


def test_primitives_balanced():
    spec = sample_scene(np.random.default_rng(0), SceneConfig(n_objects=9))
    counts = np.bincount([int(o.primitive) for o in spec.objects], minlength=3)
    assert counts.tolist() == [3, 3, 3]


def test_rasterizer_agrees_with_exact_geometry(renderer):
    """pybullet's segmentation and the exact z-buffer see the same object almost everywhere."""
    spec = sample_scene(np.random.default_rng(5))
    _, seg = renderer.render(spec, KINECT_V2)
    T_cw = np.linalg.inv(spec.T_world_camera)
    rays = pixel_rays(KINECT_V2).reshape(-1, 3)
    ts = np.stack([exact_intersection(o, T_cw, rays)[0] for o in spec.objects])
    exact = np.where(np.isfinite(ts).any(0), ts.argmin(0), -1).reshape(seg.shape)
    obj = (exact >= 0) | (seg >= 0)
    assert (exact[obj] == seg[obj]).mean() > 0.95


@pytest.mark.parametrize("kwargs, msg", [
    (dict(n_objects=-1), "n_objects must be >= 0"),
    (dict(n_objects=2.5), "must be an integer"),
    (dict(size_min=(0.3, 0.05, 0.1)), "size_min <= size_max"),
    (dict(size_min=(-0.1, 0.05, 0.1)), "0 < size_min"),
    (dict(size_min=(0.10, 0.05, 0.10), size_max=(0.25, 0.08, 0.31)), "no diameter"),
    (dict(distance=(1.5, 0.8)), "distance range"),
    (dict(elevation_deg=(30, 120)), "elevation_deg range"),
    (dict(cylinder_lying=2.0), "probability"),
])
def test_impossible_parameters_give_clear_errors(kwargs, msg):
    with pytest.raises(SceneError, match=msg):
        SceneConfig(**kwargs)


def test_too_many_objects_fail_fast_with_a_clear_error():
    cfg = SceneConfig(n_objects=150, attempts=50, restarts=2)
    t = time.perf_counter()
    with pytest.raises(SceneError, match="could not place 150 objects"):
        sample_scene(np.random.default_rng(0), cfg)
    assert time.perf_counter() - t < 60            # bounded: a guard against hangs, not a benchmark


def test_zero_objects_is_an_empty_desk():
    scan = simulate(0, SceneConfig(n_objects=0))
    assert (scan.labels["object_id"] == -1).all() and scan.valid.any()


def test_bad_seed():
    with pytest.raises(SceneError, match="seed"):
        simulate(-3)


def test_box_ray_faces():
    T = np.eye(4)
    T[2, 3] = 1.0
    t, face, n = raycast.intersect_box(np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.0]]), T, (0.1, 0.1, 0.1))
    assert t[0] == pytest.approx(0.9) and face[0] == 5      # -z face faces the camera
    assert np.allclose(n[0], [0, 0, -1])
    assert math.isinf(t[1]) and face[1] == -1


def test_resting_height_of_turned_shapes():
    from repro.scene import resting_height

    R = Rotation.from_euler("zy", [30, 90], degrees=True).as_matrix()    # turned about its own axis, laid down
    assert resting_height(OP.CYLINDER, (0.1, 0.1, 0.22), R) == pytest.approx(0.05)
    assert resting_height(OP.CYLINDER, (0.1, 0.1, 0.22), np.eye(3)) == pytest.approx(0.11)
    assert resting_height(OP.SPHERE, (0.14,) * 3, R) == pytest.approx(0.07)
    spec = single_object(OP.CYLINDER, (0.1, 0.1, 0.22), R)
    rays = pixel_rays(KINECT_V2).reshape(-1, 3)
    T_cw = np.linalg.inv(spec.T_world_camera)
    t, _, _ = exact_intersection(spec.objects[0], T_cw, rays)
    hit = rays[np.isfinite(t)] * t[np.isfinite(t), None]
    world = hit @ spec.T_world_camera[:3, :3].T + spec.T_world_camera[:3, 3]
    assert world[:, 2].min() == pytest.approx(0.0, abs=2e-3)       # the visible underside reaches the desk


def test_noise_scale_doubles_the_depth_spread():
    from repro.camera import KinectV2Noise

    exact = simulate(4, EXACT)
    spread = []
    for scale in (1.0, 2.0):
        noisy = simulate(4, SceneConfig(noise=KinectV2Noise(scale=scale)))
        both = exact.valid & noisy.valid
        spread.append((noisy.points[..., 2][both] - exact.points[..., 2][both]).std())
    assert 1.7 < spread[1] / spread[0] < 2.3
    with pytest.raises(ValueError, match="scale"):
        KinectV2Noise(scale=-1.0)


def test_first_kinect_scans_come_in_disparity_steps_that_grow_with_distance():
    import numpy as np

    from repro.camera import KinectV1Noise, disparity_steps
    from repro.data.statistics import depth_level_gaps, sensor_statistics
    from repro.scene import SceneConfig, SceneError, simulate, with_sensor

    # the sensor's levels: ~1 mm apart at 0.6 m, ~2.9 mm at 1 m, ~8 mm at 1.7 m (z squared)
    for z0, step in ((0.6, 1.0), (1.0, 2.9), (1.7, 8.3)):
        levels = np.unique(disparity_steps(np.linspace(z0 - 0.02, z0 + 0.02, 2000)))
        assert abs(np.median(np.diff(levels)) * 1000 - step) < 0.6, z0
    scan = simulate(4, with_sensor(SceneConfig(n_objects=4), "kinect1"))
    assert scan.points.shape == (480, 640, 3) and isinstance(scan.meta["noise"], dict)
    assert scan.meta["noise"]["model"] == "kinect1"
    assert 2.0 <= 1000 * np.median(depth_level_gaps(scan)) <= 4.0
    v2 = simulate(4, SceneConfig(n_objects=4))
    assert 1000 * np.median(depth_level_gaps(v2)) < 0.5                  # time of flight: continuous depths
    s1, s2 = sensor_statistics(scan), sensor_statistics(v2)
    assert s1["table_rms_mm"] > s2["table_rms_mm"] and s1["normal_noise_deg"] > s2["normal_noise_deg"]
    exact = simulate(4, with_sensor(SceneConfig(n_objects=4, noise=KinectV1Noise(enabled=False)), "kinect1"))
    assert exact.points.shape == (480, 640, 3)
    import pytest
    with pytest.raises(SceneError, match="sensor must be one of"):
        with_sensor(SceneConfig(), "kinect3")


def test_colour_image_is_shaded_from_the_exact_hits():
    """Object pixels in their palette colour, the desk in its own, white where a ray meets nothing."""
    from repro.scene import _DESK_RGBA, _PALETTE, desk_depth

    scan = simulate(3, EXACT)
    rgb = scan.rgb.astype(float)
    obj = scan.labels["object_id"]
    for i in range(3):
        px = rgb[obj == i]
        lit = px / (255 * _PALETTE[i])                       # one brightness per pixel for all channels
        assert len(px) and np.ptp(lit, axis=1).max() < 0.05 and lit.min() > 0.5
    on_desk = desk_depth(scan.T_world_camera, KINECT_V2, EXACT.desk_half_size)[-1].reshape(obj.shape)
    seen = ~np.isnan(scan.points[..., 2])
    nothing, desk = ~on_desk & ~seen, seen & (obj < 0)        # (an object beyond the range is unlabelled)
    assert nothing.any() and (scan.rgb[nothing] == 255).all()
    lit = rgb[desk] / (255 * np.asarray(_DESK_RGBA[:3]))
    assert desk.any() and np.ptp(lit, axis=1).max() < 0.05


def test_scans_made_by_worker_processes_are_the_ones_made_here(tmp_path, monkeypatch):
    from repro.data.scans import POOL_FROM, load_or_simulate

    monkeypatch.setenv("REPRO_BUILD", str(tmp_path))
    cfg = SceneConfig(n_objects=2)
    seeds = list(range(50, 50 + POOL_FROM))
    made = list(load_or_simulate(seeds, cfg, progress=False, workers=2))
    again = list(load_or_simulate(seeds[::-1], cfg, progress=False))[::-1]      # from the cache now
    for seed, a, b in zip(seeds, made, again):
        here = simulate(seed, cfg)
        for s in (a, b):
            assert s.meta["seed"] == seed
            np.testing.assert_array_equal(s.points, here.points)
            np.testing.assert_array_equal(s.rgb, here.rgb)
            for k in here.labels:
                np.testing.assert_array_equal(s.labels[k], here.labels[k])


def test_map_scans_in_worker_processes_gives_what_one_process_gives(tmp_path, monkeypatch):
    import functools

    from repro.baselines.curvature import scan_features
    from repro.data.scans import MAP_POOL_FROM, map_scans

    monkeypatch.setenv("REPRO_BUILD", str(tmp_path))
    cfg = SceneConfig(n_objects=1)
    seeds = list(range(70, 70 + MAP_POOL_FROM))
    func = functools.partial(scan_features)
    pooled = list(map_scans(func, seeds, cfg, progress=False, workers=2))
    here = list(map_scans(func, seeds, cfg, progress=False, workers=1))     # the scans from the cache now
    assert len(pooled) == len(seeds)
    for (xa, ya), (xb, yb) in zip(pooled, here):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ya, yb)


@pytest.mark.parametrize("scale, lateral_px", [(1.0, 0.5), (2.5, 0.3)])
def test_compiled_kinect_v2_noise_is_bit_for_bit_the_array_form(scale, lateral_px):
    """The compiled kernel against the model's numpy array form (as first written), to the bit."""
    from repro.camera import _v2_noisy_points, axial_sigma

    rng = np.random.default_rng(3)
    intr = KINECT_V2
    idx = np.sort(rng.choice(intr.width * intr.height, 50_000, replace=False))
    z = rng.uniform(0.5, 4.5, idx.size)
    th = np.where(rng.random(idx.size) < 0.01, math.pi / 2, rng.uniform(0.0, math.pi / 2, idx.size))
    g = rng.standard_normal((3, idx.size), dtype=np.float32)
    got = np.full((intr.width * intr.height, 3), np.nan, np.float32)
    _v2_noisy_points(z, th, idx, g, scale, scale * lateral_px, intr.fx, intr.fy, intr.cx, intr.cy, intr.width, got)
    zn = (z + g[0] * (scale * axial_sigma(z, th))).astype(np.float32)
    v, u = np.divmod(idx, intr.width)
    want = np.full_like(got, np.nan)
    want[idx, 0] = (u + g[1] * (scale * lateral_px) - intr.cx) * (zn / intr.fx)
    want[idx, 1] = (v + g[2] * (scale * lateral_px) - intr.cy) * (zn / intr.fy)
    want[idx, 2] = zn
    assert np.array_equal(got, want, equal_nan=True)


def test_box_rays_column_by_column_match_the_row_form():
    rng = np.random.default_rng(4)
    for _ in range(20):
        T = np.eye(4)
        T[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        T[:3, 3] = [rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.6, 1.5)]
        half = rng.uniform(0.02, 0.15, 3)
        dirs = np.column_stack([rng.uniform(-0.4, 0.4, (500, 2)), np.ones(500)])
        dirs[:5, :2] = 0.0                              # rays along an axis of the camera: 1/0 slabs
        t, face, n = raycast.intersect_box(dirs, T, half)
        o, d = raycast._to_local(T, dirs)                # the (N, 3) form, as first written
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (-half - o) * (1.0 / d), (half - o) * (1.0 / d)
        tmin = np.where(np.isnan(np.minimum(t1, t2)), -np.inf, np.minimum(t1, t2))
        tmax = np.where(np.isnan(np.maximum(t1, t2)), np.inf, np.maximum(t1, t2))
        enter, axis = tmin.max(1), tmin.argmax(1)
        hit = (enter <= tmax.min(1)) & (enter > 0)
        assert hit.any()
        assert np.array_equal(t, np.where(hit, enter, np.inf))
        sign = -np.sign(d[np.arange(len(d)), axis])
        assert np.array_equal(face, np.where(hit, 2 * axis + (sign < 0), -1))
