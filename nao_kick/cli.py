"""``nao-kick``: one command line for the project's jobs.

    nao-kick eval --controller stand --episodes 10 --json out.json
    nao-kick report out/figures/*.json        # a Markdown table of evaluation records [--by angle|distance]
    nao-kick leaderboard --protocol standard --workers 2 --out out/leaderboard/standard
    nao-kick bench env --json bench.json
    nao-kick bench timestep
    nao-kick bench vision --json vision.json
    nao-kick vision --episodes 1 --out DIR    # annotated frames + video
    nao-kick vision fit-model                 # refit nao_kick/models/vision/vision_model.json
    nao-kick bench wbosc | interfaces | push
    nao-kick identify-servos  # refit nao_kick/models/wbosc/servo_gains.json
    nao-kick calibrate-kick   # remeasure nao_kick/models/wbosc/kick_calibration_{cmm,cp}[_v6][_delay1].json
    nao-kick model            # regenerate nao_kick/models/nao from the parameter table
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from nao_kick.jsonio import write_json_atomic


def _write_json(payload: dict, path: Path | None) -> None:
    if path is None:
        return
    write_json_atomic(path, payload)
    print(f"wrote {path}")


def _format(value: object) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_format(v) for v in value) + "]"
    return str(value) if isinstance(value, int | str) else f"{value:.4g}"


def _number(value: float, spec: str) -> str:
    """``value`` formatted by ``spec`` (a width first, or none); "—" in that width for NaN (nothing measured)."""
    width = spec.split(".")[0]
    return f"{'—':>{int(width or 0)}}" if math.isnan(value) else f"{value:{spec}}"


def _cmd_eval(args: argparse.Namespace) -> int:
    from nao_kick.eval.entries import RESIDUAL_ENTRY, policy_entry, resolve_entry
    from nao_kick.eval.runner import EvalConfig, evaluate

    if args.policy and args.controller not in (None, RESIDUAL_ENTRY):
        raise ValueError(f"--policy DIR runs the WBOSC with that residual: it goes with --controller {RESIDUAL_ENTRY} "
                         f"or alone, not with --controller {args.controller}")
    controller = policy_entry(args.policy) if args.policy else resolve_entry(args.controller or "stand", args.timing)
    config = EvalConfig(controller=controller, episodes=args.episodes, seed=args.seed, noise=args.noise,
                        ball_obs=args.ball_obs, timing=args.timing, randomize=args.randomize, workers=args.workers,
                        plan_latency=args.plan_latency)
    result = evaluate(config, progress=not args.quiet)
    agg = result.aggregate
    print(f"controller={config.controller} episodes={agg['episodes']} seeds={config.seed}…"
          f"{config.seed + config.episodes - 1} noise={config.noise} ball_obs={config.ball_obs} "
          f"timing={config.timing} randomize={config.randomize} backend={result.backend}"
          f"{f' plan_latency={config.plan_latency}' if config.plan_latency else ''}"
          f"{'' if result.complete else ' (interrupted)'}")
    for key, value in agg.items():
        print(f"  {key:34s} {_format(value)}")
    if args.json:
        result.write_json(args.json)
        print(f"wrote {args.json}")
    return 0 if result.complete else 130


def _cmd_leaderboard(args: argparse.Namespace) -> int:
    from nao_kick.controllers.registry import controller_names
    from nao_kick.eval.entries import RESIDUAL_ENTRY, policy_entry, resolve_entry
    from nao_kick.eval.leaderboard import HEADER_FILE, load_rows, run
    from nao_kick.eval.leaderboard_report import write_reports
    from nao_kick.eval.protocols import protocol

    entries = args.entries.split(",") if args.entries else ([] if args.policy else controller_names())
    entries += [policy_entry(p) for p in args.policy]
    if RESIDUAL_ENTRY in entries and not args.report_only:  # as its policy folder: the run records its hash
        timings = sorted({c.timing for c in protocol(args.protocol).conditions})
        if len(timings) != 1:
            raise ValueError(f"{RESIDUAL_ENTRY}: protocol {args.protocol!r} runs timings {timings}; give each "
                             f"policy with --policy DIR")
        entries = [resolve_entry(e, timings[0]) for e in entries]
    out = args.out or Path("out") / "leaderboard" / args.protocol
    if args.report_only:  # the reports (and videos) of the runs the folder holds; nothing runs
        header_path = out / HEADER_FILE
        if not header_path.exists():
            raise ValueError(f"{out} holds no leaderboard run (no {HEADER_FILE})")
        header = json.loads(header_path.read_text())
        if header["protocol"]["name"] != args.protocol:
            raise ValueError(f"{out} holds a run of protocol {header['protocol']['name']!r}, not {args.protocol!r}")
        entries, rows = header["entries"], load_rows(out)
    else:
        try:
            rows = run(args.protocol, entries, out, workers=args.workers, executor=args.executor,
                       progress=not args.quiet)
        except KeyboardInterrupt:
            print(f"interrupted: the finished runs are kept in {out}; the same command resumes", file=sys.stderr)
            return 130
    command = f"nao-kick leaderboard --protocol {args.protocol} --entries {','.join(entries)}"
    if args.video:
        from nao_kick.eval.leaderboard_video import write_videos

        for path in write_videos(out, protocol(args.protocol), entries, progress=not args.quiet):
            print(f"wrote {path}")
    for path in write_reports(out, command):
        print(f"wrote {path}")
    print((out / "leaderboard.md").read_text())
    print(f"{len(rows)} runs in {out}")
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    from nao_kick.training.train import train

    run_dir = train(args.config, seed=args.seed, timesteps=args.timesteps, out=args.out, resume=args.resume,
                    n_envs=args.n_envs, env_id=args.env, eval_freq=args.eval_freq, eval_episodes=args.eval_episodes,
                    checkpoint_freq=args.checkpoint_freq, progress=not args.quiet,
                    command="nao-kick " + " ".join(sys.argv[1:]), vec_env=args.vec_env,
                    num_threads=args.num_threads or None)
    record = json.loads((run_dir / "run.json").read_text())
    last = record["segments"][-1]
    print(f"{record['algo']} on {record['env_id']}, seed {record['seed']}: {record['timesteps']} steps, "
          f"{last['wall_time_s']:.0f} s, {last['env_steps_per_s']:.0f} env steps/s including updates"
          + (" (interrupted: saved; continue with --resume)" if last.get("interrupted") else ""))
    print(f"run folder: {run_dir}")
    return 130 if last.get("interrupted") else 0


def _cmd_curves(args: argparse.Namespace) -> int:
    from nao_kick.training.curves import load_curve, plot, summarize

    curves = [load_curve(run) for run in args.runs]
    base = None
    if args.base is not None:
        if not args.base.exists():
            raise ValueError(f"no evaluation record at {args.base}")
        base = float(json.loads(args.base.read_text())["aggregate"]["success_rate"])
    plot(curves, args.out, base)
    summary = {"base_record": str(args.base) if args.base else None, "base_success": base,
               "methods": summarize(curves, base)}
    for method, row in summary["methods"].items():
        print(f"{method}: seeds {row['seeds']}, {len(row['steps'])} evaluations of {row['episodes_per_evaluation']} "
              f"episodes, final mean success {row['final_mean_success']:.0%}, at or above the base from "
              f"{row['steps_to_base'] if row['steps_to_base'] is not None else 'no evaluation on'}")
    if args.json:
        write_json_atomic(args.json, summary)
    print(f"wrote {args.out}")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from nao_kick.deploy.export import export_bundle

    if (args.policy is None) == (not args.untrained):
        raise ValueError("give --policy DIR or --untrained")
    policy = args.policy
    if args.untrained:
        from nao_kick.training.policy_dir import save_untrained

        policy = save_untrained(args.out.with_name(args.out.name + "-policy"), timing=args.timing)
    out = export_bundle(policy, args.out)
    contract = json.loads((out / "contract.json").read_text())
    for name, digest in contract["files"].items():
        print(f"wrote {out / name}  sha256 {digest[:12]}…")
    print(f"wrote {out / 'contract.json'} (policy {contract['policy']!r}, timing {contract['timing']['name']})")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    import numpy as np

    from nao_kick.deploy.perception import PerceptionInput
    from nao_kick.deploy.runtime import PLAN_LATENCY_CYCLES, KickRuntime, serve

    latency = PLAN_LATENCY_CYCLES if args.plan_latency is None else args.plan_latency
    perception = PerceptionInput(args.perception_socket) if args.perception_socket else None
    with KickRuntime(args.bundle, backend=args.backend, ramp_s=args.ramp_s,
                     command=(args.direction_deg, args.distance), timing=args.timing,
                     plan_latency_cycles=latency, plan_wait=args.plan_wait, perception=perception) as runtime:
        stats = serve(runtime, args.socket)
        planner = runtime.planner.stats
    times = np.array(stats.cycle_s) * 1e3
    print(f"{stats.cycles} cycles, {stats.malformed} malformed packets, {stats.errors} errors, {stats.overruns} "
          f"over budget, {stats.rate_clamped} rate-clamped" + (
              f"; cycle median {np.median(times):.2f} ms, p99 {np.percentile(times, 99):.2f} ms, max "
              f"{times.max():.2f} ms" if times.size else ""))
    if planner.searches:
        print(f"{planner.searches} plan searches (median {np.median(planner.search_s) * 1e3:.1f} ms in the planner "
              f"process), {planner.late} late")
    return 0


def _cmd_lola_sim(args: argparse.Namespace) -> int:
    from nao_kick.deploy.lola_sim import serve
    from nao_kick.eval.metrics import aggregate

    rows = serve(args.episodes, seed=args.seed, timing=args.timing, noise=args.noise, ball_obs=args.ball_obs,
                 randomize=args.randomize, socket_path=args.socket, realtime=args.realtime, json_path=args.json)
    for key, value in aggregate(rows).items():
        print(f"  {key:34s} {_format(value)}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from nao_kick.eval.report import markdown

    missing = [str(p) for p in args.records if not p.exists()]
    if missing:
        raise ValueError(f"no evaluation record at {', '.join(missing)}")
    print(markdown(args.records, by=args.by))
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.name == "env":
        from nao_kick.bench.env_throughput import run

        out = run(steps=args.steps or 250, repeats=args.repeats, timing=args.timing, ball_obs=args.ball_obs)
        print(f"env_steps_per_s           {out['env_steps_per_s']:.0f}  (ball_obs {out['ball_obs']})")
        print(f"physics_only_steps_per_s  {out['physics_only_steps_per_s']:.0f}")
        print(f"ratio                     {out['ratio']:.3f}  (timing {out['timing']}, "
              f"physics {1 / out['physics_dt_s']:.0f} Hz, control {1 / out['control_dt_s']:.1f} Hz)")
        print(f"ratio_pairwise_median     {out['ratio_pairwise_median']:.3f}  ({out['rounds']} rounds side by side)")
    elif args.name == "wbosc":
        from nao_kick.bench.wbosc import run

        out = run()
        for key, value in out.items():
            if key != "by_backend":
                print(f"{key:28s} {value:.4g}" if isinstance(value, float) else f"{key:28s} {value}")
        for backend, row in out["by_backend"].items():
            print(f"  {backend:17s} step median {row['wbosc_step_us_median']:6.0f} µs  p99 "
                  f"{row['wbosc_step_us_p99']:6.0f} µs  (update + solve {row['solve_us_median']:4.0f} µs, warm "
                  f"{row['solve_us_warm'] or float('nan'):4.0f} µs)  "
                  f"env {row['env_steps_per_s_with_wbosc']:5.0f} steps/s")
    elif args.name == "runtime":
        from nao_kick.bench.runtime import run

        out = run(bundle=args.bundle)
        for key in ("cycle", "cycle_without_plan_search", "cycle_while_plan_search_runs", "first_cycle_of_a_kick",
                    "plan_search_in_planner_process"):
            row = out[key]
            print(f"{key:30s} n {row['n']:5d}" + (f"  median {row['median_ms']:.3f} ms  p99 {row['p99_ms']:.3f} ms  "
                                                   f"max {row['max_ms']:.2f} ms" if row["n"] else ""))
        print(f"plan latency {out['plan_latency_cycles']} cycles, {out['late_plans']} plans late")
        for backend, row in out["residual_network"].items():
            print(f"residual network ({backend:5s})  median {row['median_ms']:.3f} ms  p99 {row['p99_ms']:.3f} ms")
        print(f"period {out['period_ms']:.1f} ms, budget {out['budget_ms']:.1f} ms, overruns {out['overruns']}")
    elif args.name == "training":
        from nao_kick.bench.training import run

        out = run(env_steps=args.steps or 2000, timesteps=args.timesteps, config=args.config, vec_env=args.vec_env,
                  num_threads=args.num_threads or None)
        print(f"env_steps_per_s_with_wbosc  {out['env_steps_per_s_with_wbosc']:.0f}  ({out['env_id']}, one env, "
              f"zero residual, {out['env_steps']} steps)")
        print(f"training_steps_per_s        {out['training_steps_per_s']:.0f}  ({out['algo']}, {out['n_envs']} "
              f"envs, {out['vec_env']}, {out['num_threads'] or 'default'} torch threads, {out['training_timesteps']} "
              f"steps in {out['training_wall_s']:.1f} s, updates included)")
        print(f"ratio                       {out['ratio']:.3f}")
    elif args.name == "kick-range":
        from nao_kick.bench.kick_range import run

        out = run(timing=args.timing)
        print("strike  offset   foot   ball  ball/foot  peak |q̇|/ω₀ hip knee ankle  saturated  travel  rolling  "
              "roll/peak  fell")
        for row in out["rows"]:
            share = row["peak_joint_speed_share"].values()
            print(f"{row['strike_speed_mps']:4.1f}   {row['ball_offset_m']:+.2f}  {row['foot_speed_mps']:5.2f}  "
                  f"{row['ball_speed_mps']:5.2f}   {row['ball_to_foot']:5.2f}      "
                  + "  ".join(f"{s:4.2f}" for s in share)
                  + f"       {row['saturated_share']:5.0%}    {row['ball_travel_m']:5.2f}   "
                  f"{row['rolling_speed_mps']:5.2f}     {_number(row['roll_to_peak'], '5.2f')}  {row['fell']}")
        print(f"the ball rolls at {_number(out['roll_to_peak_median'], '.2f')} × its peak speed (median); the SPL "
              "targets ask for peak ball speeds of " + ", ".join(
                  f"{_number(n['peak_speed_mps'], '.2f')} m/s ({n['distance_m']} m)"
                  for n in out["needed_peak_speed_mps"].values()))
    elif args.name == "latency":
        from nao_kick.bench.latency import run

        out = run(kicks_per_foot=args.kicks, workers=args.workers)
        print(f"strike {out['strike_speed_mps']} m/s, seeds {out['seeds'][0]}…{out['seeds'][1]} × both feet; "
              f"{out['conditions']}")
        print(f"{'variant':40s} falls  ball [m/s]  travel [m]  peak tilt [°]   standing (kicks that stood): "
              "sole unloaded  gyro [rad/s]")
        for row in out["rows"]:
            medians = (_number(row["ball_speed_mps_median"], "5.2f"), _number(row["ball_travel_m_median"], "5.2f"),
                       _number(row["peak_tilt_deg_median"], "5.1f"))
            standing = (_number(row["standing_unloaded_share_median"], "5.0%"),
                        _number(row["standing_gyro_rms_median"], "5.2f"))
            print(f"{row['variant']:40s} {row['falls']:2d}/{row['kicks']:<2d}   {medians[0]}       {medians[1]}"
                  f"        {medians[2]}                    {row['standing_kicks']:2d}      {standing[0]}         "
                  f"{standing[1]}")
    elif args.name == "push":
        from nao_kick.bench.push import run

        out = run(trials=args.trials, noise=args.noise, balance_kind=args.balance)
        for row in out["results"]:
            print(f"ball {row['speed_mps']:4.1f} m/s  survive: balance on {row['survive_balance_on']:.0%}  "
                  f"balance off {row['survive_balance_off']:.0%}")
    elif args.name == "interfaces":
        from nao_kick.bench.interface_tracking import run

        out = run()
        for name, rows in out["results"].items():
            for joint, row in rows.items():
                print(f"{name:12s} {joint:15s} rms {row['rms_error_rad']:.4f} rad  "
                      f"amplitude growth {row['amplitude_growth']:.3f}")
    elif args.name == "vision":
        from nao_kick.bench.vision import run

        out = run(samples=args.samples, noise=args.noise)
        for key, value in out.items():
            if not key.endswith("by_distance"):
                print(f"{key:28s} {value:.4g}" if isinstance(value, float) else f"{key:28s} {value}")
        print("distance [m]   frames  detected  error median [m]  p95 [m]  median/distance")
        for row in out["by_distance"]:
            lo, hi = row["distance_m"]
            med, p95, rel = row["error_m_median"], row["error_m_p95"], row["error_rel_median"]
            print(f"{lo:4.1f}–{hi:<4.1f}     {row['frames']:5d}  {row['detection_rate'] or 0:8.3f}  "
                  f"{med if med is None else f'{med:15.4f}'}  {p95 if p95 is None else f'{p95:7.4f}'}  "
                  f"{rel if rel is None else f'{rel:15.4f}'}")
    else:
        from nao_kick.bench.timestep_accuracy import run

        out = run()
        print(f"reference {out['reference_hz']:.0f} Hz, {out['duration_s']} s scripted run; "
              f"encoder resolution {out['encoder_resolution_rad']:.2e} rad")
        for rate, row in out["results"].items():
            print(f"  {rate:>7s}: " + "  ".join(f"{k} {v:.2e}" for k, v in row.items()))
    _write_json(out, args.json)
    return 0


def _cmd_vision(args: argparse.Namespace) -> int:
    if args.action == "fit-model":
        from nao_kick.bench.vision import fit_error_model
        from nao_kick.env.vision.error_model import default_model_path

        model = fit_error_model(samples=args.samples, seed=args.seed, noise=args.noise)
        path = args.out or default_model_path()
        model.save(path)
        print(f"wrote {path} ({len(model.bins)} bins from {args.samples} frames)")
        return 0
    from nao_kick.vision_view import run

    if args.out is None:
        raise ValueError("nao-kick vision needs --out DIR")
    for summary in run(args.out, episodes=args.episodes, seed=args.seed, noise=args.noise):
        print(json.dumps(summary))
    print(f"wrote frames, vision.mp4 and summary.json under {args.out}")
    return 0


def _cmd_identify(args: argparse.Namespace) -> int:
    from nao_kick.calibration.servos import identify_servo_gains
    from nao_kick.controllers.interfaces import default_gains_path

    identification = identify_servo_gains()
    print(identification.report())
    print("D/K per motor class [s]: " + ", ".join(f"{k} {v:.4f}" for k, v in identification.damping_ratio.items()))
    path = args.out or default_gains_path()
    identification.gains.save(path)
    print(f"wrote {path}")
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from nao_kick.calibration.kick import DELAY_CALIBRATED_TIMINGS, calibrate_kick
    from nao_kick.controllers.kick_calibration import DEFAULT_BALL_OFFSETS, DEFAULT_SPEEDS, default_calibration_path
    from nao_kick.robot.latency import MAX_EXTRA_CYCLES

    if args.extra_delay and args.timing not in DELAY_CALIBRATED_TIMINGS:
        raise ValueError(f"--extra-delay: the {args.timing} kick has one calibration of every robot "
                         f"(per delay: {', '.join(DELAY_CALIBRATED_TIMINGS)})")
    delays = args.extra_delay or (list(range(MAX_EXTRA_CYCLES + 1)) if args.timing in DELAY_CALIBRATED_TIMINGS
                                  else [None])
    if args.out is not None and len(args.balance) * len(delays) > 1:
        raise ValueError("calibrate-kick --out writes one file: name one --balance and one --extra-delay")
    for balance in args.balance:
        for extra in delays:
            cal = calibrate_kick(tuple(args.speeds or DEFAULT_SPEEDS), tuple(args.offsets or DEFAULT_BALL_OFFSETS),
                                 balance=balance, timing=args.timing, repeats=args.repeats, workers=args.workers,
                                 extra_delay=extra)
            path = cal.save(args.out or default_calibration_path(balance, args.timing, extra or 0))
            robots = "any delay" if extra is None else f"+{extra} cycle"
            print(f"wbosc-{balance} ({robots}): strongest kick {cal.max_distance():.2f} m at the nominal spot; "
                  "aim offsets " + ", ".join(f"{f} {o:+.1f}°" for f, o in cal.direction_offsets_deg.items())
                  + f"; wrote {path}")
    return 0


def _cmd_record(args: argparse.Namespace) -> int:
    from nao_kick.calibration.keyframes import record_keyframes

    print(f"wrote {record_keyframes(args.out)}")
    return 0


def _cmd_model(args: argparse.Namespace) -> int:
    from nao_kick.env.assets import write_model_folder

    for path in write_model_folder(args.out):
        print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nao-kick", description="NAO kick benchmark and controllers")
    sub = parser.add_subparsers(dest="command", required=True)

    lb = sub.add_parser("leaderboard", help="run entries on a versioned protocol (resumable) and write its reports")
    lb.add_argument("--protocol", required=True,
                    help="standard | spl-best-kick | moving-ball | push | v6 | noise-sweep | mismatch-sweep")
    lb.add_argument("--entries", default=None,
                    help="comma-separated controller names, wbosc-residual (the released residual of the protocol's "
                         "timing) or package.module:factory (default: every registered controller)")
    lb.add_argument("--workers", type=int, default=1, help="parallel processes (Ray: CPUs for a local cluster)")
    lb.add_argument("--executor", default="local", help="local (default) | ray")
    lb.add_argument("--out", type=Path, default=None, help="run folder (default: out/leaderboard/PROTOCOL)")
    lb.add_argument("--policy", action="append", default=[],
                    help="a policy folder as an entry (repeatable; with --entries, in addition to them)")
    lb.add_argument("--video", action="store_true",
                    help="also film the first run of every entry (× condition, × target) into OUT/videos/*.mp4")
    lb.add_argument("--report-only", action="store_true",
                    help="write the reports (and --video) of what OUT holds, running nothing")
    lb.add_argument("--quiet", action="store_true", help="no progress bar")
    lb.set_defaults(func=_cmd_leaderboard)

    ev = sub.add_parser("eval", help="evaluate a controller over seeded kick episodes (v1's conditions by default)")
    ev.add_argument("--controller", default=None,
                    help="registered controller name, wbosc-residual (the released residual of --timing; with "
                         "--policy DIR that one), package.module:factory or policy:DIR (default: stand)")
    ev.add_argument("--policy", default=None,
                    help="a policy folder (the WBOSC + its residual); alone or with --controller wbosc-residual")
    ev.add_argument("--episodes", type=int, default=10)
    ev.add_argument("--seed", type=int, default=0, help="episode i uses seed SEED+i")
    ev.add_argument("--noise", default="nominal", help="none | nominal (default) | harsh")
    ev.add_argument("--ball-obs", default="vision", help="vision (default: rendered cameras) | vision_model | oracle")
    ev.add_argument("--timing", default="v5", help="v5 (100 Hz) | v6 (83.3 Hz, 36 ms)")
    ev.add_argument("--randomize", action=argparse.BooleanOptionalAction, default=True,
                    help="randomize the robot (default; --no-randomize: the nominal robot, the controllers' model)")
    ev.add_argument("--workers", type=int, default=1, help="parallel processes")
    ev.add_argument("--plan-latency", type=int, default=0,
                    help="cycles from asking for a kick plan to its taking effect (0: at once; nao-kick run: 10)")
    ev.add_argument("--json", type=Path, default=None, help="write per-episode rows and the aggregate here")
    ev.add_argument("--quiet", action="store_true", help="no progress bar")
    ev.set_defaults(func=_cmd_eval)

    tr = sub.add_parser("train", help="train a policy with stable-baselines3 from a zoo-format config (resumable)")
    tr.add_argument("--config", default="ppo", help="a YAML path or a shipped config: ppo | sac | ppo_scratch")
    tr.add_argument("--env", default=None, help="the env id, when the config has several")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--timesteps", type=int, default=None, help="override the config's n_timesteps")
    tr.add_argument("--n-envs", type=int, default=None, help="override the config's n_envs")
    tr.add_argument("--vec-env", choices=("subproc", "dummy"), default=None,
                    help="one process per env (the default for n_envs > 1) or all in this one")
    tr.add_argument("--num-threads", type=int, default=1, help="PyTorch's threads (0: PyTorch's default, one per core)")
    tr.add_argument("--out", type=Path, default=Path("out/runs"), help="where run folders go")
    tr.add_argument("--resume", type=Path, default=None, help="a run folder: continue from its newest checkpoint")
    tr.add_argument("--eval-freq", type=int, default=20_000, help="env steps between evaluations")
    tr.add_argument("--eval-episodes", type=int, default=10)
    tr.add_argument("--checkpoint-freq", type=int, default=50_000, help="env steps between checkpoints")
    tr.add_argument("--quiet", action="store_true", help="no progress bar")
    tr.set_defaults(func=_cmd_train)

    cu = sub.add_parser("curves", help="learning curves (success rate vs env steps) from training runs' logs")
    cu.add_argument("runs", type=Path, nargs="+", help="run folders (nao-kick train's)")
    cu.add_argument("--base", type=Path, default=None, help="an evaluation record (nao-kick eval --json): the base")
    cu.add_argument("--out", type=Path, default=Path("out/learning_curves.png"))
    cu.add_argument("--json", type=Path, default=None, help="write the summary here")
    cu.set_defaults(func=_cmd_curves)

    ex = sub.add_parser("export", help="a policy folder as a robot bundle (ONNX, numpy weights, contract)")
    ex.add_argument("--policy", type=Path, default=None, help="a policy folder (nao-kick train's RUN/policy)")
    ex.add_argument("--untrained", action="store_true",
                    help="export an untrained residual (the WBOSC alone) instead, to build and test deployment")
    ex.add_argument("--timing", default="v6", help="--untrained: the timing preset (default v6, LoLA's)")
    ex.add_argument("--out", type=Path, required=True, help="the bundle folder")
    ex.set_defaults(func=_cmd_export)

    ru = sub.add_parser("run", help="the onboard runtime: the bundle's WBOSC + residual on LoLA packets")
    ru.add_argument("--bundle", type=Path, required=True)
    ru.add_argument("--socket", default="/tmp/robocup", help="LoLA's socket (or nao-kick lola-sim's)")
    ru.add_argument("--backend", default="onnx", help="onnx (ONNX Runtime) | numpy")
    ru.add_argument("--ramp-s", type=float, default=1.0, help="stiffness ramp at start and stop [s]")
    ru.add_argument("--timing", default="v6", help="the robot's timing (LoLA: v6); a bundle of another is refused")
    ru.add_argument("--direction-deg", type=float, default=0.0, help="the kick command without KickCommand packets")
    ru.add_argument("--distance", type=float, default=2.0, help="[m] the kick command without KickCommand packets")
    ru.add_argument("--plan-latency", type=int, default=None,
                    help="cycles (≥ 1) from asking for a kick plan to its taking effect (the search runs in a "
                         "process of its own; default: deploy.runtime.PLAN_LATENCY_CYCLES, 10)")
    ru.add_argument("--perception-socket", default=None,
                    help="bind this Unix datagram socket for Ball / KickCommand messages from the robot's perception "
                         "and behaviour (deploy/perception.py; e.g. /tmp/nao-kick-perception)")
    ru.add_argument("--plan-wait", action="store_true",
                    help="a late plan waits for its due cycle (the in-process controller's commands, exactly)")
    ru.set_defaults(func=_cmd_run)

    ls = sub.add_parser("lola-sim", help="serve LoLA from the simulation (one client; lock-step unless --realtime)")
    ls.add_argument("--episodes", type=int, default=20)
    ls.add_argument("--seed", type=int, default=0)
    ls.add_argument("--timing", default="v6")
    ls.add_argument("--noise", default="nominal")
    ls.add_argument("--ball-obs", default="vision")
    ls.add_argument("--randomize", action=argparse.BooleanOptionalAction, default=True)
    ls.add_argument("--socket", default="/tmp/robocup")
    ls.add_argument("--realtime", action="store_true", help="pace at the control rate; a late command is skipped")
    ls.add_argument("--json", type=Path, default=None, help="write the episodes' rows here")
    ls.set_defaults(func=_cmd_lola_sim)

    rep = sub.add_parser("report", help="a Markdown table of evaluation records (nao-kick eval --json)")
    rep.add_argument("records", type=Path, nargs="+", help="evaluation JSON files")
    # report.BREAKDOWNS' keys, spelled out: importing it here would load the env package for every command
    rep.add_argument("--by", choices=("angle", "distance"),
                     help="one table per record, its episodes binned by the target's angle (10° bins, + outwards of "
                          "the ball's foot) or distance (1 m bins): rates, clauses missed, direction offset, travel")
    rep.set_defaults(func=_cmd_report)

    be = sub.add_parser("bench", help="run a benchmark (prints figures, optional JSON)")
    be.add_argument("name", choices=("env", "timestep", "vision", "wbosc", "interfaces", "push", "runtime",
                                     "kick-range", "latency", "training"))
    be.add_argument("--bundle", type=Path, default=None, help="runtime: a bundle (default: an untrained v6 one)")
    be.add_argument("--trials", type=int, default=10, help="push: trials per speed and controller")
    be.add_argument("--kicks", type=int, default=8, help="latency: kicks per foot and variant")
    be.add_argument("--workers", type=int, default=1, help="latency: parallel processes")
    be.add_argument("--balance", default="cmm", help="push: balance controller, cmm | cp")
    be.add_argument("--steps", type=int, default=None,
                    help="env: control steps per round (default 250); training: the env's steps (default 2000)")
    be.add_argument("--timesteps", type=int, default=8192, help="training: the training run's env steps")
    be.add_argument("--config", default="ppo", help="training: the training config")
    be.add_argument("--vec-env", choices=("subproc", "dummy"), default=None, help="training: as nao-kick train's")
    be.add_argument("--num-threads", type=int, default=1, help="training: PyTorch's threads (0: its default)")
    be.add_argument("--repeats", type=int, default=20, help="env: rounds, env and physics alternating (best of each)")
    be.add_argument("--timing", default="v5", help="env, kick-range: timing preset")
    be.add_argument("--ball-obs", default="oracle", help="env: ball observation mode")
    be.add_argument("--samples", type=int, default=400, help="vision: frames measured")
    be.add_argument("--noise", default="nominal", help="vision, push: sensor noise level")
    be.add_argument("--json", type=Path, default=None)
    be.set_defaults(func=_cmd_bench)

    vi = sub.add_parser("vision", help="vision debug view, or fit the vision_model error model")
    vi.add_argument("action", nargs="?", choices=("view", "fit-model"), default="view")
    vi.add_argument("--episodes", type=int, default=1)
    vi.add_argument("--seed", type=int, default=0)
    vi.add_argument("--noise", default="nominal")
    vi.add_argument("--samples", type=int, default=3000, help="fit-model: frames measured")
    vi.add_argument("--out", type=Path, default=None, help="view: output folder; fit-model: model file")
    vi.set_defaults(func=_cmd_vision)

    ide = sub.add_parser("identify-servos", help="identify the servo gains K, D for the black-box interface")
    ide.add_argument("--out", type=Path, default=None,
                     help="output file (default: nao_kick/models/wbosc/servo_gains.json)")
    ide.set_defaults(func=_cmd_identify)

    cal = sub.add_parser("calibrate-kick", help="measure rest distance vs strike speed of the WBOSC kick")
    cal.add_argument("--balance", nargs="+", choices=("cmm", "cp"), default=["cmm", "cp"])
    cal.add_argument("--speeds", type=float, nargs="+", default=None, help="strike speeds [m/s] (default 0.4…2.0)")
    cal.add_argument("--offsets", type=float, nargs="+", default=None,
                     help="ball x offsets from the nominal spot [m] (default: kick_calibration.DEFAULT_BALL_OFFSETS)")
    cal.add_argument("--timing", default="v5", choices=("v5", "v6"), help="timing preset")
    cal.add_argument("--repeats", type=int, default=3, help="kicks per foot and grid point (randomized robots)")
    cal.add_argument("--extra-delay", type=int, nargs="+", choices=(0, 1), default=None,  # (0…MAX_EXTRA_CYCLES)
                     help="the robots' extra command delay [cycles], one calibration each (default: 0 and 1 at v5, "
                          "one of both kinds of robot at v6)")
    cal.add_argument("--workers", type=int, default=1, help="parallel processes")
    cal.add_argument("--out", type=Path, default=None, help="output file (one balance only)")
    cal.set_defaults(func=_cmd_calibrate)

    rec = sub.add_parser("record-keyframes", help="record the keyframe kick from the WBOSC at the nominal spot")
    rec.add_argument("--out", type=Path, default=None,
                     help="output file (default: nao_kick/models/keyframes/kick_right.json)")
    rec.set_defaults(func=_cmd_record)

    mo = sub.add_parser("model", help="regenerate the NAO model folder from the parameter table")
    mo.add_argument("--out", type=Path, default=None, help="output folder (default: the shipped nao_kick/models/nao)")
    mo.set_defaults(func=_cmd_model)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:  # bad arguments: one clear line, no traceback
        print(f"nao-kick: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
