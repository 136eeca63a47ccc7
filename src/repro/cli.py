"""The ``repro`` command line: ``simulate``, ``segment``, ``train``, ``approximate``, ``grasp``, ``bench``.

Errors in the input (impossible parameters, unreadable files) end with a one-line
message naming the problem and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _simulate(args) -> int:
    from . import io
    from .data.scans import config_with
    from .scene import SceneConfig, simulate, with_sensor

    cfg = with_sensor(config_with(SceneConfig(n_objects=args.objects), noise_enabled=not args.no_noise), args.sensor)
    if args.mesh:
        from .everyday import EverydayConfig
        from .user_mesh import load_mesh_file, simulate_mesh

        if args.contact:
            raise ValueError("--mesh and --contact do not go together (contact scenes are of primitives)")
        mesh = load_mesh_file(args.mesh, args.primitive, args.scale, desk_half_size=cfg.desk_half_size)
        scan = simulate_mesh(args.seed, mesh, args.copies, EverydayConfig(scene=cfg))
    elif args.contact:
        from .contact import ContactConfig, simulate_contact

        scan = simulate_contact(args.seed, ContactConfig(scene=cfg, n_groups=args.groups))
    else:
        scan = simulate(args.seed, cfg)
    if args.no_rgb:
        scan.rgb = None
    out = io.save_npz(scan, Path(args.out))
    n = int(scan.valid.sum())
    print(f"wrote {out}: {len(scan.meta['objects'])} objects, {n} valid points")
    return 0


def _segment(args) -> int:
    import warnings

    from .segmentation import SegmentationConfig, save_segmentation, segment

    scan = _read_scan(Path(args.scan))
    real = _recorded(scan)
    cfg = SegmentationConfig(step2=not args.step1_only, object_split=args.split,
                             boundary_angle=_step2_angle(args, real), plane_distance=_support_band(args, real))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # reported below, once
        seg = segment(scan, cfg)
    for note in seg.warnings:
        print(f"repro segment: warning: {note}", file=sys.stderr)
    save_segmentation(seg, Path(args.out))
    n_seg = int(seg.segment_label.max()) + 1
    print(f"wrote {args.out}: {seg.n_objects} objects, {n_seg} surface segments")
    return 0


def _train(args) -> int:
    from .network import TrainConfig
    from .data.segments import DataConfig
    from .training import train_or_load

    from .training import model_file

    default_data, default_train = DataConfig(), TrainConfig()       # chapter 3's protocol
    data = DataConfig(n_train_scenes=default_data.n_train_scenes if args.train_scenes is None else args.train_scenes,
                      n_val_scenes=default_data.n_val_scenes if args.val_scenes is None else args.val_scenes)
    train_cfg = TrainConfig(epochs=default_train.epochs if args.epochs is None else args.epochs)
    net, history, _ = train_or_load(data, train_cfg, retrain=args.retrain)
    last = history.iloc[-1] if len(history) else {}
    print(f"model ready: {model_file(data, train_cfg)} "
          f"(validation accuracy {float(last.get('val_accuracy', float('nan'))):.3f})")
    if args.real:
        from . import cache
        from .real_training import FOR_REAL_SCANS, network_key, real_scan_data, train_on

        real_data = real_scan_data(data)
        train_on(FOR_REAL_SCANS, real_data, train_cfg)
        k = network_key(FOR_REAL_SCANS, real_data, train_cfg)[0]
        print(f"model for real recordings ready: {cache.path(k, '.pt')} "
              f"(trained on the mOSD learn split's real segments, chapter 9)")
    return 0


def _recorded(scan) -> bool:
    """Whether ``scan`` is a recording (a .pcd, .ply or mOSD scene) rather than one of ``repro simulate``'s
    scans, which carry the simulator's noise model in their meta."""
    return "noise" not in scan.meta


def _step2_angle(args, real: bool) -> float:
    """Step 2's boundary angle: ``--boundary-angle``, else the one for real recordings (chapter 9) where
    ``real``, else chapter 2's."""
    from .real_training import REAL_SCAN_ANGLE
    from .segmentation import SegmentationConfig

    if args.boundary_angle is not None:
        return args.boundary_angle
    return REAL_SCAN_ANGLE if real else SegmentationConfig().boundary_angle


def _support_band(args, real: bool) -> float:
    """The desk's band in metres: ``--support-band`` (millimetres), else the one for real recordings
    (chosen on the mOSD learn split, chapter 2) where ``real``, else chapter 2's for simulated scans."""
    from .real_training import REAL_SCAN_BAND
    from .segmentation import SegmentationConfig

    if args.support_band is None:
        return REAL_SCAN_BAND if real else SegmentationConfig().plane_distance
    if not 0 < args.support_band <= 100:
        raise ValueError(f"--support-band is in millimetres and must lie in (0, 100], got {args.support_band:g}")
    return args.support_band / 1000


def _read_scan(path: Path):
    """A scan file (:func:`repro.io.load_scan`), or a scene of the project's compact mOSD copy."""
    from . import io
    from .data import mosd

    return mosd.load(path) if mosd.is_compact(path) else io.load_scan(path)


def _approximate(args) -> int:
    from . import network
    from .pipeline import PipelineConfig, approximate, default_model, write_json

    from .grasp import GraspConfig

    from .segmentation import SegmentationConfig

    scan = _read_scan(Path(args.scan))          # the input is checked before any model is loaded
    which = args.network if args.network != "auto" else ("real" if _recorded(scan) else "simulated")
    segmentation = SegmentationConfig(object_split=args.split,        # the network's step 2 unless told
                                      boundary_angle=_step2_angle(args, which == "real"),
                                      plane_distance=_support_band(args, which == "real"))
    if args.model:
        net = network.load(args.model)
    elif which == "real":
        from .real_training import default_real_model

        net = default_real_model()
    else:
        net = default_model()
    cfg = PipelineConfig(fusion=args.fusion, grasp=GraspConfig(box_fallback=args.box_fallback,
                                                               lying_from_above=args.lying_from_above,
                                                               points_fallback=args.points_fallback),
                         segmentation=segmentation)
    result = approximate(scan, net, cfg)
    for note in result.segmentation.warnings:
        print(f"repro approximate: warning: {note}", file=sys.stderr)
    write_json(result, Path(args.out))
    kinds = ", ".join(o.primitive.label for o in result.objects) or "none"
    used = args.model or f"network for {'real recordings' if which == 'real' else 'simulated scans'}"
    print(f"wrote {args.out}: {len(result.objects)} objects ({kinds}) in {1e3 * result.timings['total']:.0f} ms "
          f"({used}, step 2 at {segmentation.boundary_angle:g} degrees, "
          f"support band {1e3 * segmentation.plane_distance:g} mm)")
    return 0


def _grasp(args) -> int:
    import json

    from . import network
    from .sim.settings import TrialConfig
    from .sim.trial import run_trial

    cfg = TrialConfig(perception="ground_truth" if args.true_shape else "network",
                      graspable_only=not args.any_size, box_fallback=args.box_fallback or args.ours,
                      sweep_check=args.sweep_check or args.ours,
                      lying_from_above=args.lying_from_above or args.ours,
                      points_fallback=args.points_fallback or args.ours)
    what = args.primitive
    if args.mesh:
        from .user_mesh import load_mesh_file

        if args.true_shape:
            raise ValueError("--true-shape needs a primitive: a mesh has no true shape to grasp by")
        what = load_mesh_file(args.mesh, args.primitive, args.scale, collision=args.collision)
    elif args.primitive is None:
        raise ValueError("name a primitive (hexahedron, cylinder or sphere) or give --mesh FILE")
    elif args.collision:
        raise ValueError("--collision goes with --mesh")
    net = None
    if not args.true_shape:
        from .pipeline import default_model

        net = network.load(args.model) if args.model else default_model()
    if args.mesh:
        from .sim.trial import run_mesh_trial

        r = run_mesh_trial(args.seed, what, net, cfg, frames=bool(args.frames))
    else:
        r = run_trial(args.seed, what, net, cfg, frames=bool(args.frames))
    if args.frames:
        from . import plots_grasping

        title = what.name if args.mesh else what
        plots_grasping.trial_frames(r.frames, f"{title}, seed {args.seed}").savefig(args.frames, dpi=110)
    additions = cfg.additions()
    print(json.dumps({**r.row(), **({"additions": additions} if additions else {})}, default=float))
    return 0


def _bench(args) -> int:
    from . import benchmarks

    for name in args.what:
        print(benchmarks.BENCHMARKS[name]().to_string(index=False))
    return 0


def _step2_option(parser) -> None:
    parser.add_argument("--boundary-angle", type=float, metavar="DEG",
                        help="step 2's boundary angle in degrees; default: 10 on recordings (.pcd, .ply, mOSD "
                             "scenes; chosen on the mOSD learn split, chapter 9), 20 on repro simulate's scans "
                             "(chapter 2)")


def _band_option(parser) -> None:
    parser.add_argument("--support-band", type=float, metavar="MM",
                        help="the desk's band in millimetres: points this close to the support plane are the "
                             "desk; default: 3.5 on recordings (.pcd, .ply, mOSD scenes; chosen on the mOSD "
                             "learn split, chapter 2), 8 on repro simulate's scans (chapter 2). A noisier sensor "
                             "than the first Kinect needs a wider band")


def _split_option(parser) -> None:
    parser.add_argument("--split", choices=["convexity+stacks", "convexity", "euclidean"], default="convexity+stacks",
                        help="object split: convexity+stacks (default, ours: separates objects that touch, and "
                             "stacked ones where one front grew over both, chapter 2), convexity (the same without "
                             "the stack cuts) or euclidean (Euclidean clustering, the paper's: only objects with a "
                             "gap between them)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for the docs and tests)."""
    p = argparse.ArgumentParser(prog="repro", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("simulate", help="render one simulated Kinect V2 desk scan to .npz")
    s.add_argument("--seed", type=int, default=0, help="scene seed (same seed, same scan)")
    s.add_argument("--objects", type=int, default=10, help="objects on the desk (paper: 10)")
    s.add_argument("--out", required=True, help="output .npz file")
    s.add_argument("--no-noise", action="store_true", help="exact geometry, no Kinect noise")
    s.add_argument("--sensor", choices=["kinect2", "kinect1"], default="kinect2",
                   help="kinect2 (default): Kinect V2, 512 x 424; kinect1: the first Kinect, 640 x 480, "
                        "structured-light depth steps, as in the mOSD recordings (chapter 9)")
    s.add_argument("--no-rgb", action="store_true", help="leave the colour image out")
    s.add_argument("--contact", action="store_true",
                   help="objects that touch, stand on and hide one another (settled by physics; --groups of them)")
    s.add_argument("--groups", type=int, default=4, help="with --contact: stacks, rows and single objects per scene")
    s.add_argument("--mesh", help="your own object: a mesh file (.obj or .stl, metres) put on the desk instead of "
                                  "primitives, resting as in chapter 8")
    s.add_argument("--scale", type=float, default=1.0, help="with --mesh: factor on its coordinates (0.001: millimetres)")
    s.add_argument("--primitive", choices=["hexahedron", "cylinder", "sphere"],
                   help="with --mesh: the object primitive it is (labels every pixel); default: unlabelled")
    s.add_argument("--copies", type=int, default=1, help="with --mesh: how many copies stand on the desk")
    s.set_defaults(func=_simulate)

    g = sub.add_parser("segment", help="desk removal, object split and two-step surface segmentation")
    g.add_argument("scan", help="scan file: .npz (repro simulate), .pcd or .ply")
    g.add_argument("--out", required=True, help="output .npz with object_label and segment_label")
    g.add_argument("--step1-only", action="store_true", help="skip step 2 (the boundary merge)")
    _split_option(g)
    _step2_option(g)
    _band_option(g)
    g.set_defaults(func=_segment)

    t = sub.add_parser("train", help="train (or load from the cache) the surface-primitive network "
                                     "(minutes, the first time)")
    t.add_argument("--train-scenes", type=int, help="default: chapter 3's (DataConfig)")
    t.add_argument("--val-scenes", type=int, help="default: chapter 3's (DataConfig)")
    t.add_argument("--epochs", type=int, help="default: chapter 3's (TrainConfig)")
    t.add_argument("--retrain", action="store_true", help="train even when a cached model exists")
    t.add_argument("--real", action="store_true",
                   help="also train the network for real recordings (the mOSD learn split's segments, chapter 9), "
                        "repro approximate's default on them")
    t.set_defaults(func=_train)

    a = sub.add_parser("approximate", help="object primitives, fitted shapes and grasps of a scan, as JSON")
    a.add_argument("scan", help="scan file: .npz (repro simulate), .pcd or .ply")
    a.add_argument("--out", required=True, help="output .json")
    a.add_argument("--model", help="network file (.pt, repro.network.save); default: the cached network of --network")
    a.add_argument("--network", choices=["auto", "real", "simulated"], default="auto",
                   help="auto (default): real for recordings (.pcd, .ply, mOSD scenes), simulated for repro "
                        "simulate's scans; real: trained on real Kinect segments with step 2 at the angle chosen "
                        "for them (chapter 9); simulated: chapter 3's, trained on simulated Kinect V2 scans "
                        "(chapters 4-8)")
    _split_option(a)
    _step2_option(a)
    _band_option(a)
    a.add_argument("--fusion", default="weighted_sum", help="likelihood integration (repro.fusion.METHODS)")
    a.add_argument("--box-fallback", action="store_true",
                   help="ours, not the paper's: where no grasp of the fitted primitive fits the hand, "
                        "give the grasps of the box fitted to the object's points (chapter 8)")
    a.add_argument("--lying-from-above", action="store_true",
                   help="ours, not the paper's: grasp the curved side of a lying cylinder straight from above "
                        "(chapter 8)")
    a.add_argument("--points-fallback", action="store_true",
                   help="ours, not the paper's: after the rule grasps, list the box's grasps and grasps from "
                        "above across narrow slabs of the object's points (chapter 8)")
    a.set_defaults(func=_approximate)

    r = sub.add_parser("grasp", help="one simulated JACO2 grasp trial (chapter 7); prints its outcome as JSON")
    r.add_argument("primitive", nargs="?", choices=["hexahedron", "cylinder", "sphere"],
                   help="the object to grasp; with --mesh, the primitive the mesh is scored against (optional)")
    r.add_argument("--mesh", help="grasp your own object: a mesh file (.obj or .stl, metres)")
    r.add_argument("--collision", help="with --mesh: its collision mesh (e.g. a V-HACD decomposition; default: the mesh)")
    r.add_argument("--scale", type=float, default=1.0, help="with --mesh: factor on its coordinates (0.001: millimetres)")
    r.add_argument("--seed", type=int, default=1000, help="trial seed (size, pose, noise); reported trials: 1000..1029")
    r.add_argument("--model", help="network file; default: the cached default model")
    r.add_argument("--true-shape", action="store_true", help="grasp rules on the true shape (no scan, no network)")
    r.add_argument("--any-size", action="store_true", help="the paper's whole size range, also objects wider than the hand")
    r.add_argument("--frames", help="write the trial's image sequence to this PNG")
    r.add_argument("--box-fallback", action="store_true",
                   help="ours: grasp the object's box where the fitted primitive offers no grasp that fits (chapter 8)")
    r.add_argument("--sweep-check", action="store_true",
                   help="ours: close the fingers at the grasp pose first and grasp higher where they would "
                        "reach the desk (chapter 8)")
    r.add_argument("--lying-from-above", action="store_true",
                   help="ours: grasp the curved side of a lying cylinder straight from above (chapter 8)")
    r.add_argument("--points-fallback", action="store_true",
                   help="ours: where no grasp before them can be executed, try the box's grasps, then grasps "
                        "from above across narrow slabs of the object's points (chapter 8)")
    r.add_argument("--ours", action="store_true", help="all four of our additions (chapter 8's 'ours')")
    r.set_defaults(func=_grasp)

    from .benchmarks import BENCHMARKS

    b = sub.add_parser("bench", help="run benchmarks and print their figures")
    b.add_argument("what", nargs="*", choices=sorted(BENCHMARKS), default=sorted(BENCHMARKS))
    b.set_defaults(func=_bench)
    return p


def main(argv=None) -> int:
    """Entry point of the ``repro`` console script."""
    from .io import ScanFormatError
    from .scene import SceneError
    from .fitting import FitError
    from .segmentation import SegmentationError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (SceneError, ScanFormatError, SegmentationError, FitError, ValueError, OSError) as e:
        print(f"repro {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
