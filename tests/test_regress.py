import pandas as pd

from repro import regress


def _write(d, name, df):
    d.mkdir(parents=True, exist_ok=True)
    df.to_csv(d / name, index=False)


def fig(rate=0.95, successes=285, method="proposed"):
    return pd.DataFrame({"method": [method, "RANSAC"], "n": [300, 300], "successes": [successes, 270],
                         "rate": [rate, 0.9], "ci_low": [rate - 0.03, 0.86], "ci_high": [rate + 0.02, 0.93]})


def test_identical_tables_pass(tmp_path):
    _write(tmp_path / "ref", "fig7.csv", fig())
    _write(tmp_path / "new", "fig7.csv", fig())
    assert regress.compare_dirs(tmp_path / "new", tmp_path / "ref") == []
    assert regress.main([str(tmp_path / "new"), str(tmp_path / "ref")]) == 0


def test_drift_beyond_two_points_fails_loudly(tmp_path, capsys):
    _write(tmp_path / "ref", "fig7.csv", fig(rate=0.95, successes=285))
    _write(tmp_path / "new", "fig7.csv", fig(rate=0.92, successes=276))
    problems = regress.compare_dirs(tmp_path / "new", tmp_path / "ref")
    assert any("'rate'" in p for p in problems) and any("'successes'" in p for p in problems)
    assert regress.main([str(tmp_path / "new"), str(tmp_path / "ref")]) == 1
    assert "figure regression FAILED" in capsys.readouterr().err


def test_small_drift_within_tolerance_passes(tmp_path):
    _write(tmp_path / "ref", "fig7.csv", fig(rate=0.95, successes=285))
    _write(tmp_path / "new", "fig7.csv", fig(rate=0.94, successes=283))
    assert regress.compare_dirs(tmp_path / "new", tmp_path / "ref") == []


def test_renamed_method_missing_file_and_changed_columns_fail(tmp_path):
    _write(tmp_path / "ref", "fig7.csv", fig())
    _write(tmp_path / "ref", "fig8.csv", fig())
    _write(tmp_path / "new", "fig7.csv", fig(method="other"))
    problems = regress.compare_dirs(tmp_path / "new", tmp_path / "ref")
    assert any("fig8.csv: not regenerated" in p for p in problems)
    assert any("'method'" in p for p in problems)
    _write(tmp_path / "new", "fig8.csv", fig().drop(columns="ci_high"))
    assert any("columns differ" in p for p in regress.compare_dirs(tmp_path / "new", tmp_path / "ref"))


def test_timings_are_not_compared(tmp_path):
    _write(tmp_path / "ref", "benchmarks.csv", pd.DataFrame({"measure": ["x"], "value": [100.0]}))
    _write(tmp_path / "ref", "fig7.csv", fig())
    _write(tmp_path / "new", "benchmarks.csv", pd.DataFrame({"measure": ["x"], "value": [900.0]}))
    _write(tmp_path / "new", "fig7.csv", fig())
    assert regress.compare_dirs(tmp_path / "new", tmp_path / "ref") == []


def test_measurements_compare_relatively_and_mixed_columns_cell_by_cell():
    assert regress.column_kind("median_size_error_m", pd.Series([0.0032])) == "number"
    assert regress.column_kind("step 2", pd.Series([544.0, 0.94])) == "auto"
    assert regress.close(0.0033, 0.0032, "number") and not regress.close(0.005, 0.0032, "number")
    assert regress.close(0.93, 0.941) and not regress.close(0.91, 0.941)


def test_committed_results_agree_with_themselves():
    assert regress.compare_dirs(regress.paths.results_dir(), regress.paths.results_dir()) == []


def test_cgal_rows_get_the_wider_tolerance_and_units_their_floor():
    ref = fig(method="Efficient RANSAC (CGAL)")
    new = ref.copy()
    new.loc[0, "rate"] += 0.03
    new.loc[0, "successes"] += 11
    assert regress.compare_tables(new, ref) == []
    plain = fig()
    moved = plain.copy()
    moved.loc[0, "rate"] += 0.03
    assert regress.compare_tables(moved, plain)
    a = pd.DataFrame({"median_cylinder_axis_error_deg": [0.0128]})
    b = pd.DataFrame({"median_cylinder_axis_error_deg": [0.0107]})
    assert regress.compare_tables(a, b) == []
    assert regress.compare_tables(pd.DataFrame({"median_cylinder_axis_error_deg": [1.2]}), b)


def test_one_item_of_a_small_sample_is_within_tolerance_two_are_not():
    ref = pd.DataFrame({"primitive": ["cylinder"], "trials": [30], "successes": [28], "rate": [28 / 30]})
    one = ref.assign(successes=27, rate=27 / 30)
    two = ref.assign(successes=25, rate=25 / 30)
    assert regress.compare_tables(one, ref) == []
    assert any("'rate'" in p for p in regress.compare_tables(two, ref))


def test_varying_network_rows_get_the_wider_tolerance_and_others_do_not():
    ref = pd.DataFrame({"ablation": ["sensor noise", "reference", "grid size N"],
                        "setting": ["noise doubled", "chapter 3 network", "N = 20 (60 scenes)"],
                        "segments": [780, 522, 522], "surface_rate": [0.64, 0.77, 0.92]})
    new = ref.copy()
    new.loc[0, "surface_rate"] += 0.04
    assert regress.compare_tables(new, ref) == []
    new.loc[1, "surface_rate"] += 0.04
    new.loc[2, "surface_rate"] += 0.04           # the small-protocol networks reproduce exactly now
    assert len(regress.compare_tables(new, ref)) == 2
    step1 = pd.DataFrame({"ablation": ["segmentation"], "setting": ["step 1 only (step 2 off)"],
                          "segments": [1108], "surface_rate": [0.519]})
    moved = step1.assign(surface_rate=0.490)          # seen between two clean regenerations
    assert regress.compare_tables(moved, step1) == []


def test_a_cgal_column_gets_the_unseeded_tolerance():
    ref = pd.DataFrame({"mesh": ["brick"], "n": [30], "Efficient RANSAC (CGAL) rate": [0.80], "proposed rate": [0.80]})
    new = ref.assign(**{"Efficient RANSAC (CGAL) rate": 0.84})
    assert regress.compare_tables(new, ref) == []
    assert len(regress.compare_tables(new.assign(**{"proposed rate": 0.9}), ref)) == 1


def test_cgal_rows_of_small_samples_allow_their_sampling_scatter():
    ref = pd.DataFrame({"method": ["Efficient RANSAC (CGAL)", "proposed"], "n": [150, 150],
                        "successes": [126, 126], "rate": [0.84, 0.84]})
    new = ref.assign(successes=[118, 126], rate=[118 / 150, 0.84])       # seen between two runs
    assert regress.compare_tables(new, ref) == []
    far = ref.assign(successes=[100, 126], rate=[100 / 150, 0.84])
    assert len(regress.compare_tables(far, ref)) == 2                        # 17 points: drift
    moved = ref.assign(successes=[126, 118], rate=[0.84, 118 / 150])
    assert len(regress.compare_tables(moved, ref)) == 2                      # the seeded method may not


def test_everyday_tables_allow_a_cpu_change_and_still_catch_drift(tmp_path):
    # chapter 8's per-mesh rows: 2 of 72 soup cans moved between two machines (2.8 points)
    ref = pd.DataFrame({"scale": [1.5, 1.0], "mesh": ["YcbTomatoSoupCan", "YcbPottedMeatCan"], "n": [72, 20],
                        "proposed rate": [1.0, 0.55]})
    cpu = ref.assign(**{"proposed rate": [70 / 72, 0.55]})
    assert regress.compare_tables(cpu, ref, varying=True) == []
    assert len(regress.compare_tables(cpu, ref)) == 1                    # the normal tolerance would flag it
    other_cpu = ref.assign(**{"proposed rate": [1.0, 0.35]})           # 4 of 20, as seen between two machine types
    assert regress.compare_tables(other_cpu, ref, varying=True) == []
    drift = ref.assign(**{"proposed rate": [0.90, 0.15]})               # 7 of 72 and 8 of 20: beyond sampling noise
    assert len(regress.compare_tables(drift, ref, varying=True)) == 2
    # end-to-end on the 40 chips cans: 32 on an AVX2 machine, 23 on one with native bfloat16
    chips = pd.DataFrame({"scale": [1.0], "mesh": ["YcbChipsCan"], "n": [40],
                          "end-to-end 3D ShapeNets rate": [0.8]})
    moved = chips.assign(**{"end-to-end 3D ShapeNets rate": [23 / 40]})
    assert len(regress.compare_tables(moved, chips, varying=True)) == 1          # 3 standard errors: just over
    assert regress.compare_tables(moved, chips, varying=True, sigmas=4.0) == []  # the per-mesh table's 4
    assert len(regress.compare_tables(chips.assign(**{"end-to-end 3D ShapeNets rate": [0.45]}), chips,
                                      varying=True, sigmas=4.0)) == 1             # 14 of 40: beyond it
    for d in ("ref", "new"):
        _write(tmp_path / d, "everyday_by_object.csv", ref if d == "ref" else cpu)
        _write(tmp_path / d, "fig7.csv", fig())
    assert regress.compare_dirs(tmp_path / "new", tmp_path / "ref") == []
    _write(tmp_path / "new", "fig7.csv", fig(rate=0.95 - 2.8 / 100))    # fig7 keeps the 2-point tolerance
    assert any(p.startswith("fig7.csv: row 0, 'rate'") for p in regress.compare_dirs(tmp_path / "new", tmp_path / "ref"))


def test_per_trial_listings_are_not_compared():
    assert {"grasp_trials.csv", "everyday_grasp_trials.csv"} <= regress.SKIP_FILES


def test_interval_bounds_may_move_as_far_as_one_item_moves_them():
    import pandas as pd

    from repro.eval.rates import wilson_interval
    from repro.regress import compare_tables

    def row(k, n=10):
        lo, hi = wilson_interval(k, n)
        return {"mesh": "m", "trials": n, "successes": k, "rate": k / n, "ci_low": lo, "ci_high": hi}

    ref = pd.DataFrame([row(9)])
    assert compare_tables(pd.DataFrame([row(8)]), ref) == []           # one trial of ten
    assert compare_tables(pd.DataFrame([row(10)]), ref) == []
    assert compare_tables(pd.DataFrame([row(7)]), ref)                  # two trials: drift


def test_a_small_group_at_all_right_allows_a_second_draw_either_way():
    # chapter 9's stacked boxes: end-to-end 16 of 16 on one machine type, 13 of 16 on another
    ref = pd.DataFrame({"group": ["boxes", "stacked boxes"], "objects": [28, 16], "end-to-end": [26 / 28, 1.0]})
    other = ref.assign(**{"end-to-end": [26 / 28, 13 / 16]})
    assert regress.compare_tables(other, ref, varying=True) == []
    assert regress.compare_tables(ref, other, varying=True) == []
    assert len(regress.compare_tables(ref.assign(**{"end-to-end": [26 / 28, 9 / 16]}), ref, varying=True)) == 1


def test_interval_bounds_of_large_samples_move_with_the_rate_they_bound():
    # chapter 6's end-to-end network: 297 of 300 on one machine type, 293 on another (1.3 points)
    import pandas as pd

    from repro.eval.rates import wilson_interval
    from repro.regress import compare_tables

    def row(k, n=300):
        lo, hi = wilson_interval(k, n)
        return {"method": "m", "n": n, "successes": k, "rate": k / n, "ci_low": lo, "ci_high": hi}

    ref = pd.DataFrame([row(297)])
    assert compare_tables(pd.DataFrame([row(293)]), ref) == []
    assert compare_tables(pd.DataFrame([row(285)]), ref)               # 4 points: drift


def test_chapter_9_groups_allow_four_standard_errors_and_no_more():
    # the network trained on real segments alone: 16 of 16 stacked boxes on one machine type, 10 on another
    ref = pd.DataFrame({"group": ["boxes", "stacked boxes"], "objects": [28, 16], "proposed (real)": [27 / 28, 1.0]})
    other = ref.assign(**{"proposed (real)": [27 / 28, 10 / 16]})
    assert regress.compare_tables(other, ref, varying=True)                       # 3 standard errors: flagged
    assert regress.compare_tables(other, ref, varying=True, sigmas=4.0) == []
    assert regress.compare_tables(ref.assign(**{"proposed (real)": [27 / 28, 8 / 16]}), ref, varying=True,
                                  sigmas=4.0)


def test_cgal_rows_are_compared_as_two_independent_draws():
    # chapter 8's 325 surfaces at scale 1.5: two runs gave 285 and 267 (CI, 2026-12-21)
    from repro.eval.rates import wilson_interval
    def row(k):
        lo, hi = wilson_interval(k, 325)
        return pd.DataFrame({"scale": [1.5, 1.5], "method": ["Efficient RANSAC (CGAL)", "RANSAC"], "n": [325, 325],
                             "successes": [k, 285], "rate": [k / 325, 285 / 325], "ci_low": [lo, 0.8367],
                             "ci_high": [hi, 0.9083]})
    ref = row(285)
    ref.loc[1, ["ci_low", "ci_high"]] = ref.loc[0, ["ci_low", "ci_high"]].to_numpy()
    seen, drift = row(267), row(240)
    for t in (seen, drift):
        t.loc[1, ["ci_low", "ci_high"]] = ref.loc[1, ["ci_low", "ci_high"]].to_numpy()
    assert regress.compare_tables(seen, ref, varying=True) == []
    assert len(regress.compare_tables(drift, ref, varying=True)) == 4       # 14 points: drift
