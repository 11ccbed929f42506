"""The `scbw` command line (scripts/scbw wraps it after setting up the environment).

    scbw run [SCENARIO] [--headless] [--duration S] [--summary FILE.json] [--out FILE.mcap]
    scbw pulse --preset kick|step_over [--at SIM_TIME]   (or --leg, --weights, --duration)
    scbw replay FILE [--rate R] [--topics ...]
    scbw bench [--json FILE] [--duration S]
    scbw tune SCENARIO [--duration S] [--generations G] [--popsize P] [--out FILE.json]
    scbw stability [SCENARIO] [--at-cycle K] [--cycles N] [--eps E] [--coordinate NAME] [--json FILE]
    scbw convergence [SCENARIO] [--duration S] [--halvings N] [--json FILE]
    scbw convergence [SCENARIO] --local [--settle S] [--points N] [--horizon S] [--halvings N] [--json FILE]
    scbw sweep SCENARIO [KEY=V1,V2,... ...] [--free | --random N [--sigma S] [--seed K]] [--free-table FILE] [--grid]
               [--at T] [--duration S] [--start-perturbation RAD] [--json FILE]

Bad input (a parameter or scenario file, a command-line value) stops with a message that
names the file, the key and what was expected, and a non-zero exit status; no traceback
and no simulation.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

from scbw_core.params import ParamError, load_scenario

DEFAULT_SCENARIO = "normal_walking"
EXIT_BAD_INPUT = 2

# The cost terms' weights of `scbw tune` (tune.evaluate's keywords, flag --x-y -> x_y_weight): flag, default, help
TUNE_TERM_WEIGHTS = (
    ("--posture-weight", 0.0,
     "weight of the posture term (stance knee flexion beyond 20 deg, trunk lean "
     "beyond 9 deg from theta_tr,ref, ankle resting on its range limit); 0 = off"),
    ("--timing-weight", 0.0,
     "weight of the timing term (heel strikes away from the end of the pattern "
     "generator's FOW epoch, stance fraction away from the normative); 0 = off"),
    ("--rms-weight", 1.0,
     "cost per degree of limit-cycle RMS (capped at 30 deg), for a run that does not fall "
     "(default 1)"),
    ("--feature-weight", 0.0,
     "weight of the gait-feature term (BW, rad and stride fractions by which the last three "
     "right strides miss Section 3.1's features, as tests/test_gait.py asserts them); 0 = off"),
    ("--loop-weight", 0.0,
     "weight of the loop term (the walk goes on for more than half of 15 s without u_d or "
     "without u_ves: two more runs per candidate); 0 = off"),
    ("--neighbour-weight", 0.0,
     "weight of the neighbour term (the fraction of --neighbours settings around the candidate, every "
     "[free] value moved at once by --neighbour-sigma, that fall, plus the fraction of the five gait "
     "features they miss; --neighbours more runs per candidate); 0 = off"),
    ("--normative-weight", 0.0,
     "weight of the normative term (RMS, in BW and rad, of the mean right gait cycle's ground "
     "reaction and joint angles from data/normative's at the target speed); 0 = off"),
    ("--strike-weight", 0.0,
     "weight of the strike term (m/s by which the right heel slides backwards as it strikes, "
     "mean of the last three strides); 0 = off"),
    ("--propulsion-timing-weight", 0.0,
     "weight of the propulsion-timing term (fractions of stance by which the right foot's "
     "horizontal force turns forwards and peaks away from the normative stance's, mean of "
     "the last three strides); 0 = off"),
    ("--valley-weight", 0.0,
     "weight of the valley term (rad by which the right ankle's deepest plantarflexion lies "
     "below the deepest within 0.15 of a stride around toe-off, mean of the last three "
     "strides); 0 = off"),
    ("--hump-weight", 0.0,
     "weight of the hump term (BW by which the right foot's vertical reaction's peaks beyond the two most "
     "prominent stand above the 0.05 BW that makes a peak count, mean of the last three strides; 0 with two "
     "peaks or fewer; a fall misses it by 1); 0 = off"),
    ("--count-weight", 0.0,
     "weight of the feature-count term (per Section 3.1 feature, the fraction of the last "
     "three right strides that fail acceptance 2's check; a run that falls fails each); "
     "0 = off"),
    ("--knee-weight", 0.0,
     "weight of the knee term (rad by which the right knee's most flexed angle after its most "
     "extended one in early stance stays above 3 deg of flexion, mean of the last three "
     "strides; a knee held in its lock counts how far it is from flexing); 0 = off"),
    ("--lock-weight", 0.0,
     "weight of the lock term (the right stance knee's mean knee-lock torque, Eq. 1, over body "
     "weight x leg length, last three strides; 0 for a knee held off its lock); 0 = off"),
    ("--loading-weight", 0.0,
     "weight of the loading term (m by which the right foot's ground reaction passes in front of "
     "the knee over the first 10 %% of the stride, mean of the last three strides; 0 when it "
     "passes behind, as a human's does in loading response); 0 = off"),
    ("--landing-weight", 0.0,
     "weight of the landing term (the heel's missing share of the right foot's load over the first "
     "5 %% of the stride, a bounce counting fully, plus rad of the ankle at heel strike outside the "
     "normative band; 0 for a heel rocker); 0 = off"),
    ("--whip-weight", 0.0,
     "weight of the whip term (1 - the normative / the right knee's fastest extension in late swing, "
     "mean of the last three strides, 0 when it is no faster than a human's; a fall misses it by 1); "
     "0 = off"),
    ("--strike-knee-weight", 0.0,
     "weight of the strike-knee term (rad by which the right knee's flexion at heel strike lies outside "
     "the normative band at 0 %% of the cycle, 5.6-11.2 deg at free speed, mean of the last three strides; "
     "a fall misses it by 1); 0 = off"),
    ("--support-weight", 0.0,
     "weight of the support term (BW by which both feet's vertical reaction drops, between the right heel "
     "strike and the middle of the stride, below the least a human's stance leg carries, 0.70 BW at free "
     "speed; mean of the last three strides; a fall misses it by 1); 0 = off"),
    ("--loading-response-weight", 0.0,
     "weight of the loading-response term (rad by which the right knee's flexion lies outside the normative "
     "band from heel strike to the end of loading response, 12 %% of the cycle at free speed, mean of the "
     "last three strides; a fall misses it by 1); 0 = off"),
    ("--symmetry-weight", 0.0,
     "weight of the symmetry term (m by which the hip's mean place over the stance ankle in single support "
     "differs between the right and the left leg, over the run's second half: a limp; a fall misses it by 1); "
     "0 = off"),
    ("--slip-weight", 0.0,
     "weight of the slip term (m per stride by which the right heel and toe slide backwards on the ground, "
     "Eq. 31's kinetic friction acting, mean of the last three strides: the default's toe 0.080, its heel "
     "0.001; a foot held by static friction costs 0; a fall misses each by 1); 0 = off"),
    ("--flight-weight", 100.0,
     "cost of the fraction of the run's time with both feet off the ground (a flight phase: running or "
     "bouncing, not walking); default 100, as tuning stages 1-79 ran, so 0.5 %% of the time in flight costs 0.5"),
)


def finite_number(expectation: str, ok):
    """An argparse type: a finite float for which ok(v) holds, else "expected EXPECTATION, got 'TEXT'"."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expectation}, got '{text}'") from None
        if not math.isfinite(v) or not ok(v):
            raise argparse.ArgumentTypeError(f"expected {expectation}, got '{text}'")
        return v
    return parse


positive_seconds = finite_number("a number of seconds > 0", lambda v: v > 0)
unit_fraction = finite_number("a number in (0, 1]", lambda v: 0 < v <= 1)
non_negative_float = finite_number("a number >= 0", lambda v: v >= 0)


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number > 0, got '{text}'") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a whole number > 0, got '{text}'")
    return v


def population_size(text: str) -> int:
    v = positive_int(text)
    if v < 2:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 2 (CMA-ES ranks at least two candidates "
                                         f"a generation), got '{text}'")
    return v


def positive_float(text: str) -> float:
    v = non_negative_float(text)
    if v == 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got '{text}'")
    return v


FREE_FACTORS = "0.8,0.9,1.1,1.25"     # sweep --free: the factors a value in x >= 0 is multiplied by
FREE_OFFSETS = "0.05,0.1"             # sweep --free: the steps -d, +d another value is moved by


def output_file(text: str) -> Path:
    p = Path(text)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"'{text}' is a directory, expected a file name")
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"directory '{parent}' of '{text}' does not exist")
    return p


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="scbw", description="SCBW: the neural walking model of Jo (2008).")
    sub = ap.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario")
    run.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO,
                     help=f"scenario name (scenarios/NAME.toml) or path to a scenario file (default {DEFAULT_SCENARIO})")
    run.add_argument("--headless", action="store_true", help="run the model in this process, without ROS")
    run.add_argument("--duration", type=positive_seconds, help="simulated seconds (default: the scenario's)")
    run.add_argument("--summary", type=output_file, help="write the run summary as JSON to this file")
    run.add_argument("--out", type=output_file, help="MCAP recording (graph default: runs/SCENARIO-DATE-TIME.mcap; "
                                                     "headless: none unless given)")
    run.add_argument("--quiet", action="store_true", help="no progress lines")
    run.add_argument("--change", nargs=2, action="append", metavar=("T", "KEY=V"), default=[],
                     help="with --headless: from T s on, the run goes on with this value (e.g. --change 5 "
                          "cerebrocerebellum.output_scale=4); repeat for more values or times")
    run.add_argument("--pulse", action="append", metavar="PRESET@T", default=[],
                     help="with --headless: the preset's voluntary pulse (kick or step_over, as scbw pulse --preset) at "
                          "the right leg's first swing onset from T s on; repeat for more")

    bench = sub.add_parser("bench", help="real-time factors: headless model and bare engine loop")
    bench.add_argument("--json", type=output_file, help="write the figures as JSON to this file")
    bench.add_argument("--duration", type=positive_seconds, default=10.0, help="simulated seconds per measurement")
    bench.add_argument("--repeats", type=positive_int, default=3, help="alternating measurements of each (median)")
    bench.add_argument("--scenario", default=DEFAULT_SCENARIO, help="scenario of the measurements")
    bench.add_argument("--graph-scenario", help="scenario of the graph measurement (default: --scenario)")
    bench.add_argument("--no-graph", action="store_true", help="skip the ROS graph measurement")

    pulse = sub.add_parser("pulse", help="send a voluntary pulse into a running graph")
    pulse.add_argument("--preset", choices=["kick", "step_over"], help="the paper's kick or stepping-over pulse")
    pulse.add_argument("--leg", help="right or left (custom pulse)")
    pulse.add_argument("--weights", help="W_V: nine comma-separated weights, Table 1 order (custom pulse)")
    pulse.add_argument("--duration", type=float, help="s")
    pulse.add_argument("--amplitude", type=float, help="u_p while on (default m_PG; the step-over preset's 0.35 m_PG)")
    pulse.add_argument("--at", type=float, help="simulated onset time, s (default: see scbw pulse --help)")
    pulse.add_argument("--threshold", help="theta_th ankle,knee,hip of the leg while on (custom pulse)")
    pulse.add_argument("--scenario", default=DEFAULT_SCENARIO, help="the running graph's scenario (for presets)")
    pulse.add_argument("--id", help="a name for the pulse, echoed in the status, by which this command knows its "
                                    "answer: give each pulse sent at the same time its own (default: one that is)")
    pulse.add_argument("--allow-malformed", action="store_true",
                       help="send NaN or non-positive values unchecked (to test the spinal node's checks)")

    replay = sub.add_parser("replay", help="republish a recording with its timing")
    replay.add_argument("file", type=Path)
    replay.add_argument("--rate", type=float, default=1.0, help="times real time (default 1)")
    replay.add_argument("--topics", nargs="+", help="only these topics")
    replay.add_argument("--quiet", action="store_true")
    replay.add_argument("--wait-for-subscribers", action="store_true",
                        help="start only when every replayed topic has a subscriber (at most 20 s)")

    rep = sub.add_parser("report", help="figures and gait metrics of a recording")
    rep.add_argument("file", type=Path, help="an MCAP recording of a run")
    rep.add_argument("--out", type=Path, help="output directory (default: FILE without .mcap, plus -report)")
    rep.add_argument("--compare", type=Path, help="a second recording to compare with")
    rep.add_argument("--speed-class", choices=["VerySlow", "Slow", "Free", "Fast", "VeryFast"],
                     help="normative speed class (default: from the run's speed)")

    tune = sub.add_parser("tune", help="fit the scenario's [free] parameters with CMA-ES")
    tune.add_argument("scenario", help="scenario name or file with a [free] table")
    tune.add_argument("--duration", type=positive_seconds, default=10.0)
    tune.add_argument("--generations", type=positive_int, default=60)
    tune.add_argument("--popsize", type=population_size, default=10)
    tune.add_argument("--sigma", type=unit_fraction, default=0.25, help="initial step, fraction of each range (0, 1]")
    tune.add_argument("--seed", type=positive_int, default=1)
    tune.add_argument("--target-speed", type=positive_float, default=1.2, help="m/s")
    tune.add_argument("--speed-weight", type=non_negative_float, default=10.0,
                      help="cost per m/s of mean speed away from the target, for a run that does not fall (default 10). "
                           "A run that falls pays 10 per second lost and per metre short instead, so with a heavy "
                           "speed weight falling can be the cheaper way out (tuning stage 75); --falls-miss-features "
                           "prices falls to match")
    tune.add_argument("--workers", type=positive_int, default=2)
    tune.add_argument("--dt-halving", action="store_true",
                      help="also run every candidate at half the physics step; the worse run counts")
    for flag, default, text in TUNE_TERM_WEIGHTS:
        tune.add_argument(flag, type=non_negative_float, default=default, help=text)
    tune.add_argument("--loop-all-starts", action="store_true",
                      help="with --loop-weight and --start-perturbation, run the ablations from every start and "
                           "price their mean (default: from Appendix C's start only, as tuning stages 1-81 ran)")
    tune.add_argument("--neighbours", type=positive_int, default=None, metavar="N",
                      help="with --neighbour-weight, how many settings around each candidate are run "
                           "(default 8)")
    tune.add_argument("--neighbour-sigma", type=unit_fraction, default=None, metavar="S",
                      help="with --neighbour-weight, their spread in the search's coordinates, as --sigma and "
                           "scbw sweep --random's --sigma (default 0.02)")
    tune.add_argument("--neighbour-duration", type=positive_seconds, default=None, metavar="S",
                      help="with --neighbour-weight, the seconds each runs from Appendix C's start (default 10)")
    tune.add_argument("--neighbour-redraw", action="store_true",
                      help="with --neighbour-weight, draw new neighbours each generation (the same for every "
                           "candidate of it) instead of one set for the whole search, which a search can fit")
    tune.add_argument("--falls-miss-features", action="store_true",
                      help="a run that falls misses each gait-feature term by 1 (as a run without a stride), so "
                           "the strides before a fall earn nothing; off by default, as tuning stages 1-42 ran")
    tune.add_argument("--feature-strides", type=positive_int, default=None, metavar="N",
                      help="the last N right strides the feature, strike, propulsion-timing, valley, count, knee "
                           "and whip terms read (default 3, as tuning stages 1-97 ran); more prices a feature that "
                           "comes and goes over the walk")
    tune.add_argument("--start-perturbation", type=non_negative_float, default=0.0, metavar="RAD",
                      help="also run every candidate from three starts with one hip angle changed (right hip +RAD "
                           "and -RAD, left hip +RAD); "
                           "the mean cost of the four runs counts (a gait, not one lucky run); 0 = off")
    tune.add_argument("--out", type=output_file, default=Path("tune-best.json"))

    sw = sub.add_parser("sweep", help="the walk with one value (or a grid of values, or random draws of all [free] "
                                             "values) changed, from several starts")
    sw.add_argument("scenario", help="scenario name or file")
    sw.add_argument("specs", nargs="*", metavar="KEY=V1,V2,...",
                    help="a parameter (section.key, section.key[i], section.key[*]) and the values to try")
    sw.add_argument("--free", action="store_true",
                    help="also sweep every value of the scenario's [free] table alone (one-at-a-time sensitivity): "
                         "those with a range in x >= 0 times each of --factors, the others by -/+ each of --offsets")
    sw.add_argument("--factors", help=f"with --free (default {FREE_FACTORS})")
    sw.add_argument("--offsets", help=f"with --free (default {FREE_OFFSETS})")
    sw.add_argument("--random", type=positive_int, metavar="N",
                    help="instead: N draws, each moving every value of the [free] table at once by a normal draw of "
                         "--sigma in scbw tune's coordinates, clipped to its range (a neighbourhood, not one axis at "
                         "a time)")
    sw.add_argument("--sigma", type=unit_fraction, help="with --random: the draws' spread in scbw tune's coordinates "
                                                        "(each range as [0, 1], log-scaled where it spans a factor of "
                                                        "20 or more), as its --sigma (default 0.05)")
    sw.add_argument("--seed", type=positive_int, help="with --random: the draws' seed (default 1)")
    sw.add_argument("--free-table", type=Path, metavar="FILE",
                    help="with --free or --random: use this scenario file's [free] table (keys and ranges) "
                         "around SCENARIO's own values, e.g. a tuning file's around the default")
    sw.add_argument("--grid", action="store_true", help="try every combination of the keys' values (default: "
                                                        "each value alone)")
    sw.add_argument("--duration", type=positive_seconds, default=20.0, help="simulated seconds per run (default 20)")
    sw.add_argument("--at", type=positive_seconds, metavar="T",
                    help="apply each setting's changes at T s of the run (the formed gait), not from its start, as "
                         "scbw run --change T does; --free and --random leave out the values that cannot change "
                         "during a run, and say so; a KEY=V1,... of such a value is refused")
    sw.add_argument("--start-perturbation", type=non_negative_float, default=0.03, metavar="RAD",
                    help="also run from three starts with one hip angle changed (right hip +RAD and -RAD, left "
                         "hip +RAD; default 0.03); 0 = Appendix C's start only")
    sw.add_argument("--workers", type=positive_int, default=2)
    sw.add_argument("--json", type=output_file, help="write every run's summary as JSON to this file")

    stab = sub.add_parser("stability", help="how a small perturbation of the walk grows per cycle (twin runs): "
                                            "an estimate of its limit cycle's largest Floquet multiplier")
    stab.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO, help="scenario name or file")
    stab.add_argument("--at-cycle", type=positive_int, default=3, help="perturb after this many pattern-generator cycles")
    stab.add_argument("--cycles", type=positive_int, default=5, help="cycles to follow the perturbation (>= 2)")
    stab.add_argument("--eps", type=positive_float, default=1e-5, help="size of the perturbation (m, rad, m/s or rad/s)")
    stab.add_argument("--coordinate", default="trunk_pitch_rate",
                      help="the body state entry perturbed, e.g. trunk_pitch_rate, hip_x_rate, right_knee")
    stab.add_argument("--json", type=output_file, help="write the result as JSON to this file")

    conv = sub.add_parser("convergence", help="how the walk converges with the physics step: the hip's position "
                                              "at dt, dt/2, dt/4, ... over the first seconds, or with --local from "
                                              "the same states along the walk (tests/test_gait.py's integration test)")
    conv.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO, help="scenario name or file")
    conv.add_argument("--duration", type=positive_float,
                      help="simulated seconds per run from Appendix C's start (default 1; not with --local)")
    conv.add_argument("--halvings", type=positive_int, default=2,
                      help="how many times the step is halved (default 2: dt, dt/2, dt/4)")
    conv.add_argument("--local", action="store_true",
                      help="the step's own error: copies of the same states along the walk run a short while "
                           "at each step, and the observed order of accuracy is printed")
    conv.add_argument("--settle", type=non_negative_float,
                      help="with --local: simulated seconds before the first state (default 3, convergence.SETTLE_S)")
    conv.add_argument("--points", type=positive_int,
                      help="with --local: states over one pattern-generator cycle (default 16, convergence.POINTS)")
    conv.add_argument("--horizon", type=positive_float,
                      help="with --local: how long each copy runs, s (default 0.1, convergence.HORIZON_S)")
    conv.add_argument("--json", type=output_file, help="write the result as JSON to this file")
    return ap


def run_changes(args, params, duration: float, origin: str = "run: --change") -> list[tuple[float, dict]]:
    """`scbw run --change T KEY=V ...` (args.change) as [(t, {key: value})] in time order; a ParamError
    names `origin` and what is wrong (a time outside the run, a KEY=V that is not one number, a key that
    cannot change mid-run). scripts/experiments/landing_knee.py reads its --change with it too."""
    from .headless import check_changeable
    from .sweep import parse_spec

    by_time: dict[float, dict] = {}
    for t_text, spec in args.change:
        try:
            t = float(t_text)
        except ValueError:
            t = math.nan
        if not (math.isfinite(t) and 0.0 < t < duration):
            raise ParamError(f"{origin}: expected a time in seconds between 0 and the run's {duration:g} s, "
                             f"got '{t_text}'")
        if "=" not in spec:
            raise ParamError(f"{origin}: '{spec}': expected KEY=V, one number (e.g. vestibulospinal.output_scale=0)")
        key, values = parse_spec(spec, origin)
        if len(values) != 1:
            raise ParamError(f"{origin}: '{spec}': expected one value, KEY=V")
        check_changeable([key], origin)
        if key in by_time.get(t, {}):
            raise ParamError(f"{origin}: '{key}' is changed twice at {t:g} s ({by_time[t][key]:g} and {values[0]:g})")
        by_time.setdefault(t, {})[key] = values[0]
    changes = sorted(by_time.items())
    for t, values in changes:          # each change applies to what the run has then: check them in turn
        params = params.with_values(values, origin=f"{origin} at {t:g} s")
    return changes


def run_pulses(args, params, duration: float, changes, origin: str = "run: --pulse") -> list[tuple[float, str]]:
    """`scbw run --headless --pulse PRESET@T` (args.pulse) as [(T, preset)]; a ParamError names what is
    wrong: an unknown preset, a time outside the run, or a change (--change) that would come while the
    pulse may be on its way (from T to a cycle, the pulse and the longest T_sp later), which the run's
    state cannot carry over (SpinalCord.take_state)."""
    from scbw_core.delay_line import window_steps
    from .pulse import PRESETS
    if args.pulse and params.pattern_generator.reset_on_contact:
        raise ParamError(f"{origin}: the scenario's pattern generator restarts its phase at touch-down (addition A2), "
                         "so a preset's swing onset is not known ahead")
    if args.pulse and any(k.startswith("pattern_generator.") for _, values in changes for k in values):
        raise ParamError(f"{origin}: not with a --change of the pattern generator (it moves the swing onsets)")
    out = []
    cycle = 1.0 / params.pattern_generator.f_PG
    # from T, the onset comes within a cycle; the pulse then lasts its duration and travels T_sp down,
    # and the spinal cord lets it go at the next window's start
    reach = cycle + float(params.delays.T_sp.max()) + window_steps(params) * params.simulation.dt
    for spec in args.pulse:
        preset, sep, t_text = spec.partition("@")
        if preset not in PRESETS:
            raise ParamError(f"{origin}: '{spec}': expected PRESET@T with PRESET one of {', '.join(PRESETS)}")
        try:
            t = float(t_text) if sep else math.nan
        except ValueError:
            t = math.nan
        pulse_s = PRESETS[preset]["duration"]
        latest = duration - cycle - pulse_s
        if not (math.isfinite(t) and 0.0 <= t <= latest):
            raise ParamError(f"{origin}: '{spec}': expected PRESET@T with T a time in seconds from 0 to {latest:.2f} "
                             f"(so that the pulse, within a cycle of T, ends inside the run's {duration:g} s)")
        near = [tc for tc, _ in changes if t <= tc <= t + reach + pulse_s]
        if near:
            raise ParamError(f"{origin}: '{spec}': the change at {near[0]:g} s may come while the pulse is on its way "
                             f"(up to {reach + pulse_s:.2f} s after {t:g} s); move one of them")
        out.append((t, preset))
    return out


def cmd_run(args) -> int:
    params = load_scenario(args.scenario)
    duration = args.duration or params.duration_s or 30.0
    code = 0
    for flag, given, how in (("--change", args.change, "the graph's nodes load their parameters once"),
                             ("--pulse", args.pulse, "in the graph, send one with scbw pulse")):
        if given and not args.headless:
            print(f"scbw run: error: {flag} needs --headless ({how})", file=sys.stderr)
            return EXIT_BAD_INPUT
    if args.headless:
        from .run import run_headless
        changes = run_changes(args, params, duration)
        pulses = run_pulses(args, params, duration, changes)
        summary = run_headless(params, duration, progress=not args.quiet, out=args.out, changes=changes, pulses=pulses)
    else:
        import datetime
        from .graph import run_graph
        out = args.out or Path("runs") / f"{params.scenario_name}-{datetime.datetime.now():%Y%m%d-%H%M%S}.mcap"
        code, summary = run_graph(args.scenario, params, duration, out, progress=not args.quiet)
    if summary is not None:
        text = json.dumps(summary, indent=2)
        if args.summary:
            args.summary.write_text(text + "\n")
        print(text)
    return code


def cmd_bench(args) -> int:
    from .bench import bench
    load_scenario(args.scenario)
    if args.graph_scenario:
        load_scenario(args.graph_scenario)
    figures = bench(args.duration, args.repeats, args.scenario, graph=not args.no_graph,
                    graph_scenario=args.graph_scenario)
    text = json.dumps(figures, indent=2)
    if args.json:
        args.json.write_text(text + "\n")
    print(text)
    return 0


def cmd_pulse(args) -> int:
    from .pulse import PulseArgumentError, check_cli_values, send
    params = load_scenario(args.scenario)
    try:
        check_cli_values(args)
    except PulseArgumentError as exc:
        print(f"scbw pulse: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return send(args, params)


def cmd_replay(args) -> int:
    from .reading import RecordingError
    from .replay import replay
    if not (math.isfinite(args.rate) and args.rate > 0):
        print(f"scbw replay: error: --rate: expected a number > 0, got {args.rate}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return replay(args.file, args.rate, args.topics, progress=not args.quiet,
                      wait_for_subscribers=args.wait_for_subscribers)
    except RecordingError as exc:
        print(f"scbw replay: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def cmd_report(args) -> int:
    from .reading import RecordingError
    from .report import report
    out = args.out or args.file.with_name(args.file.stem + "-report")
    try:
        m = report(args.file, out, args.compare, speed=args.speed_class)
    except RecordingError as exc:
        print(f"scbw report: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    keys = ["speed_mps", "cadence_steps_per_min", "stride_length_m", "stance_fraction", "double_support_fraction",
            "limit_cycle_rms_deg", "convergence_time_s", "normative_speed_class"]
    print(json.dumps({"report": str(out / "index.html"), **{k: m.get(k) for k in keys},
                      "joints_vs_normative": m["joints_vs_normative"], "grf_bw": m["grf_bw"],
                      "truncated": m["truncated"], "report_seconds": round(m["report_seconds"], 2)}, indent=2))
    if m["truncated"]:
        print("scbw report: the recording is cut short or damaged; the report covers what it holds", file=sys.stderr)
    return 0


def cmd_tune(args) -> int:
    params = load_scenario(args.scenario)
    if not params.free:
        raise ParamError(f"{args.scenario}: the scenario has no [free] table of parameters to tune")
    if args.timing_weight and params.pattern_generator.reset_on_contact:
        raise ParamError(f"--timing-weight: {args.scenario} turns on the phase reset (pattern_generator."
                         "reset_on_contact, addition A2); the timing term measures strikes against the "
                         "free-running pattern generator and means nothing then")
    from .tune import FEATURE_STRIDES, NEIGHBOUR_DURATION_S, NEIGHBOUR_SIGMA, NEIGHBOURS, best_scenario_path, tune
    neighbour_options = {"--neighbours": args.neighbours, "--neighbour-sigma": args.neighbour_sigma,
                         "--neighbour-duration": args.neighbour_duration,
                         "--neighbour-redraw": args.neighbour_redraw or None}
    given = [flag for flag, v in neighbour_options.items() if v is not None]
    if given and not args.neighbour_weight:
        raise ParamError(f"{', '.join(given)}: these set the neighbour term, which is off; give --neighbour-weight W "
                         "(> 0) as well")
    if args.neighbour_weight:
        from .sweep import movable_free_keys
        movable_free_keys(params, "--neighbour-weight")       # the neighbours move each [free] value (no tied vector)
    if args.out.suffix == ".toml":
        raise ParamError(f"--out {args.out}: give a .json name; the best candidate's scenario is written beside it "
                         "with .toml")
    try:
        best_scenario_path(params, args.out)
        best_scenario_path(params, args.out, mean=True)
    except ValueError as exc:
        raise ParamError(str(exc)) from None
    names = (flag[2:].replace("-", "_") for flag, _, _ in TUNE_TERM_WEIGHTS)    # --knee-weight -> knee_weight
    weights = {name: getattr(args, name) for name in names}
    best = tune(params, args.duration, args.generations, args.popsize, args.sigma, args.seed,
                args.target_speed, args.out, workers=args.workers,
                dt_halving=args.dt_halving, start_perturbation=args.start_perturbation,
                speed_weight=args.speed_weight, falls_miss_features=args.falls_miss_features,
                feature_strides=args.feature_strides or FEATURE_STRIDES, loop_all_starts=args.loop_all_starts,
                neighbours=args.neighbours or NEIGHBOURS, neighbour_sigma=args.neighbour_sigma or NEIGHBOUR_SIGMA,
                neighbour_duration=args.neighbour_duration or NEIGHBOUR_DURATION_S,
                neighbour_redraw=args.neighbour_redraw, **weights)
    print(json.dumps({k: best[k] for k in ("cost", "values", "summary") if k in best}, indent=2))
    return 0


def cmd_sweep(args) -> int:
    from .headless import frozen_keys
    from .sweep import (changeable_only, draws_summary, format_row, free_specs, parse_numbers, parse_spec, progress,
                        random_settings, sweep, write_json)

    specs = [parse_spec(t) for t in args.specs]
    if args.random is not None and (specs or args.free or args.grid):
        raise ParamError("sweep: --random moves every [free] value at once; give no KEY=V1,V2,..., --free or --grid "
                         "with it")
    if args.random is None and (args.sigma is not None or args.seed is not None):
        raise ParamError("sweep: --sigma and --seed set the draws of --random; give --random N with them")
    if not specs and not args.free and args.random is None:
        raise ParamError("sweep: give at least one KEY=V1,V2,..., --free or --random N")
    if args.free and args.grid:
        raise ParamError("sweep: --free moves one value at a time; with --grid it would try every combination of "
                         "all [free] values (4^30 runs for the default's table): use one or the other")
    if args.free_table is not None and not (args.free or args.random is not None):
        raise ParamError("sweep: --free-table gives the table that --free or --random moves; give one of them")
    given = [f"--{n}" for n in ("factors", "offsets") if getattr(args, n) is not None]
    if given and not args.free:
        raise ParamError(f"sweep: {' and '.join(given)} set the steps of --free; give --free with them")
    factors = parse_numbers(args.factors or FREE_FACTORS, "--factors", positive=True)
    offsets = parse_numbers(args.offsets or FREE_OFFSETS, "--offsets", positive=True)
    params = load_scenario(args.scenario)
    if args.free_table is not None:
        table = load_scenario(args.free_table).free
        if not table:
            raise ParamError(f"sweep --free-table: {args.free_table} has no [free] table")
        params = dataclasses.replace(params, free=dict(table))
    left_out = []
    if args.free:
        free = free_specs(params, factors, offsets)
        if args.at is not None:
            left_out = frozen_keys(k for k, _ in free)
            free = [(k, v) for k, v in free if k not in left_out]
        specs += free
    random, draws = None, None
    if args.random is not None:
        random = {"n": args.random, "sigma": 0.05 if args.sigma is None else args.sigma,
                  "seed": 1 if args.seed is None else args.seed,
                  "free_table": str(args.free_table) if args.free_table is not None else None}
        draws = random_settings(params, random["n"], random["sigma"], random["seed"])
        if args.at is not None:
            draws, left_out = changeable_only(draws)
    if left_out:
        progress(f"sweep --at {args.at:g}: left out, as they cannot change during a run: {', '.join(left_out)}")
    if args.at is not None and not specs and not draws:
        raise ParamError(f"sweep --at: nothing is left to change during the run (left out: {', '.join(left_out)})")
    rows = sweep(params, specs, args.duration, args.start_perturbation, args.grid, args.workers, log=progress,
                 draws=draws, at=args.at)
    when = "" if args.at is None else f", each change from {args.at:g} s"
    print(f"{params.scenario_name}: {args.duration:g} s from {len(rows[0]['runs'])} start(s){when}")
    for k, row in enumerate(rows):
        print("  " + format_row(row, None if random is None else (f"draw {k}" if k else "(scenario as it is)")))
    if random is not None:
        print(f"{params.scenario_name}, sigma {random['sigma']:g}, seed {random['seed']}:")
        for line in draws_summary(rows):
            print("  " + line)
    if args.json:
        write_json(args.json, params.scenario_name, args.duration, args.start_perturbation, args.grid, rows, random,
                   args.at, left_out)
    return 0


def cmd_stability(args) -> int:
    from .stability import coordinate_names, perturbation_growth

    if args.coordinate not in coordinate_names():
        raise ParamError(f"--coordinate: unknown '{args.coordinate}'; expected one of {', '.join(coordinate_names())}")
    if args.cycles < 2:
        raise ParamError(f"--cycles: expected a whole number >= 2, got {args.cycles}")
    params = load_scenario(args.scenario)
    r = perturbation_growth(params, args.at_cycle, args.cycles, args.eps, args.coordinate)
    r["scenario"] = params.scenario_name
    falls = ", ".join("no fall" if f is None else f"fell at {f:.3f} s" for f in r["fall_s"])
    if r["perturbed_at_s"] is None:
        print(f"{r['scenario']}: the run fell before cycle {args.at_cycle} ({falls}); nothing to measure")
    else:
        print(f"{r['scenario']}: {args.coordinate} + {args.eps:g} at t = {r['perturbed_at_s']:.3f} s "
              f"(reference, perturbed: {falls})")
    for k, d in enumerate(r["deviation"]):
        print(f"  cycle {args.at_cycle + 1 + k:3d}: deviation {d:.3e}")
    m = r["multiplier"]
    bounded = m is not None and m > 1 and all(f is None for f in r["fall_s"])
    print("  growth per cycle: " + ("n/a (fewer than two cycles before a fall)" if m is None else
                                    f"{m:.2f} ({'unstable' if m > 1 else 'stable'} limit cycle"
                                    + ("; neither run fell: see whether the deviation stops growing" if bounded else "")
                                    + ")"))
    if args.json:
        args.json.write_text(json.dumps(r, indent=2))
    return 0


def halving_label(k: int) -> str:
    """'dt vs dt/2', 'dt/2 vs dt/4', ...: the k-th halving of the step."""
    return f"dt/{2 ** k} vs dt/{2 ** (k + 1)}" if k else "dt vs dt/2"


def cmd_convergence(args) -> int:
    from . import convergence as cv

    local_only = [f"--{k}" for k in ("settle", "points", "horizon") if getattr(args, k) is not None]
    if args.local and args.duration is not None or local_only and not args.local:
        wrong = "--duration" if args.local else ", ".join(local_only)
        print(f"scbw convergence: error: {wrong}: " + ("not with --local (its copies run --horizon s each)"
              if args.local else "only with --local"), file=sys.stderr)
        return EXIT_BAD_INPUT
    params = load_scenario(args.scenario)
    if args.local:
        args.settle = cv.SETTLE_S if args.settle is None else args.settle
        args.points = cv.POINTS if args.points is None else args.points
        args.horizon = cv.HORIZON_S if args.horizon is None else args.horizon
        r = cv.local_step_error(params, args.settle, args.points, args.horizon, args.halvings)
        r["scenario"] = params.scenario_name
        fell = f"; the reference run fell at {r['fall_s']:.3f} s" if r["fall_s"] is not None else ""
        print(f"{r['scenario']}: the hip (x, z) {args.horizon:g} s after each of {len(r['starts_s'])} of "
              f"{args.points} states from {args.settle:g} s on, run at dt = {r['dt_s'][0] * 1e3:g} ms halved "
              f"{args.halvings} time(s){fell}")
        print("                            RMS       max (mm)")
        for k, (rms, m) in enumerate(zip(r["rms_m"], r["max_m"])):
            order = f"   observed order {r['observed_order'][k - 1]:.2f}" if k else ""
            print(f"  {halving_label(k):<22s} {rms * 1e3:8.4f}  {m * 1e3:8.4f}{order}")
        defaults = (args.settle, args.points, args.horizon) == (cv.SETTLE_S, cv.POINTS, cv.HORIZON_S)
        if defaults and args.halvings >= 2:
            print(f"  tests/test_gait.py (RMS at dt < {cv.RMS_MAX_M * 1e3:g} mm, each order > {cv.ORDER_MIN:g}): "
                  + ("passes" if cv.local_converges(r) else "fails"))
    else:
        args.duration = 1.0 if args.duration is None else args.duration
        r = cv.hip_differences(params, args.duration, args.halvings)
        r["scenario"] = params.scenario_name
        falls = [f for f in r["fall_s"] if f is not None]
        print(f"{r['scenario']}: the hip (x, z) over {args.duration:g} s at dt = {r['dt_s'][0] * 1e3:g} ms halved "
              f"{args.halvings} time(s)" + (f"; runs fell at {', '.join(f'{f:.3f}' for f in falls)} s" if falls else ""))
        print("  at t (s):              " + " ".join(f"{t:8.3f}" for t in r["times_s"]) + "      max")
        for k, (row, m) in enumerate(zip(r["by_time_m"], r["max_m"])):
            print(f"  {halving_label(k):<22s} " + " ".join(f"{v * 1e3:8.3f}" for v in row) + f"  {m * 1e3:7.3f} mm")
    if args.json:
        args.json.write_text(json.dumps(r, indent=2))
    return 0


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return {"run": cmd_run, "bench": cmd_bench, "tune": cmd_tune, "pulse": cmd_pulse,
                "replay": cmd_replay, "report": cmd_report, "stability": cmd_stability,
                "sweep": cmd_sweep, "convergence": cmd_convergence}[args.command](args)
    except ParamError as exc:
        print(f"scbw: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("scbw: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:            # e.g. piped into `head`
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
