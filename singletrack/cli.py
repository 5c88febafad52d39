"""The ``singletrack`` command."""

import argparse
import contextlib
import signal
import sys
import warnings
from pathlib import Path

from cosim.errors import UserError
from fmus import FMU_NAMES
from fmus.build import BuildError, build_all, default_build_dir, fmu_path
from fmus.catalog import describe, format_markdown, format_table
from fmus.robot import G, STALL_TORQUE, WHEEL_MOTORS

from . import simulate
from .shipped import scenario_argument, shipped_folder


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.quiet:
        from cosim.observers import Progress
        Progress.ENABLED = False
    # SIGTERM ends a run like Ctrl-C: motors stopped, log kept. Ctrl-C works even where the
    # process was started with it ignored (a script's background job): Python then leaves it so.
    for stop in (signal.SIGINT, signal.SIGTERM):
        signal.signal(stop, _interrupt)
    warnings.showwarning = _one_line_warning
    if not hasattr(args, "command"):
        parser.print_help()
        return 2
    try:
        return args.command(args)
    except (UserError, BuildError) as error:
        if args.debug:
            raise
        print(f"singletrack: {error}", file=sys.stderr)
        return getattr(error, "exit_status", 1)  # a run's: 3 a fail_if condition held, 130 interrupted
    except KeyboardInterrupt:
        print("singletrack: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of our output went away (e.g. `| head`)
        return 0


class _Version(argparse.Action):
    """--version, looked up only when asked."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help="print the version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from cosim.report import package_version
        print(f"singletrack {package_version()}")
        parser.exit()


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    """A library's warning as the command's others are: ``warning: ...``, one line."""
    print(f"warning: {message}", file=file or sys.stderr)


def _parser():
    parser = argparse.ArgumentParser(prog="singletrack", description=__doc__)
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    parser.add_argument("-q", "--no-progress", dest="quiet", action="store_true", help="draw no progress bars")
    parser.add_argument("--version", action=_Version)
    commands = parser.add_subparsers(metavar="COMMAND")

    build = commands.add_parser("build-fmus", help="build the FMUs (only those whose source changed)")
    build.add_argument("-o", "--output", type=Path, default=None,
                       help=f"folder for the FMUs (default: {default_build_dir()})")
    build.add_argument("--force", action="store_true", help="rebuild even if up to date")
    build.add_argument("--standalone", action="store_true",
                       help="FMUs that carry their Python (libpython, the standard library they use): for a "
                            "machine without Python")
    build.set_defaults(command=_build_fmus)

    listing = commands.add_parser("fmus", help="list the FMUs with their variables")
    listing.add_argument("names", nargs="*", metavar="NAME", help=f"one of {', '.join(FMU_NAMES)}")
    listing.add_argument("--markdown", action="store_true", help="print Markdown tables")
    listing.set_defaults(command=_list_fmus)

    run_parser = commands.add_parser("run", help="run a scenario through the co-simulation master")
    run_parser.add_argument("scenario", nargs="?", type=scenario_argument,
                            help="a scenario file or a shipped scenario's name (none: list the shipped ones)")
    run_parser.add_argument("-o", "--output", type=Path, default=None,
                            help="result folder (default: results/SCENARIO)")
    run_parser.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                            help="start value of a parameter, input or state (repeatable)")
    run_parser.add_argument("--stop-time", type=float, default=None, help="stop time in s")
    run_parser.add_argument("--until-interrupted", action="store_true",
                            help="no stop time (a run with hardware): it goes on, the log streaming to disk, until "
                                 "Ctrl-C or SIGTERM stop it (and the motors)")
    run_parser.add_argument("--algorithm", choices=["jacobi", "gauss-seidel"], default=None)
    run_parser.add_argument("--no-plots", dest="plots", action="store_false",
                            help="draw no plots (matplotlib is not even imported)")
    run_parser.add_argument("--timing", action="store_true",
                            help="time every FMI call: the summary splits the time into the FMUs' and the master's")
    run_parser.add_argument("--output-variables", nargs="+", metavar="COMPONENT.VARIABLE",
                            help="the variables to record (default: the scenario's record)")
    run_parser.add_argument("--input-file", type=Path, metavar="CSV",
                            help="input time series: a CSV with a time column and component.variable columns")
    run_parser.add_argument("--mat", action="store_true", default=None,
                            help="also write result.mat (MATLAB: time and a struct per component)")
    run_parser.set_defaults(command=_run)

    check = commands.add_parser("validate", help="check a scenario without running it")
    check.add_argument("scenario", type=scenario_argument)
    check.set_defaults(command=_validate)

    plan = commands.add_parser("design", help="state-feedback design (LQR, poles) for a linear model")
    plan.add_argument("model", nargs="?", help="reaction-wheel (default), gyroscopic, planar, or a scenario "
                                              "whose body parameters to use")
    plan.add_argument("--Q", help="state weight: diagonal '1,100,0.01' or matrix '1 0 0; 0 100 0; 0 0 0.01'")
    plan.add_argument("--R", help="input weight (default 1)")
    plan.add_argument("--poles", help="closed-loop poles instead of LQR, e.g. '-20,-6+2j,-6-2j'")
    plan.add_argument("--gain", help="evaluate a given gain vector K (u = -K x)")
    plan.add_argument("--sample-period", type=float, default=0.01, help="controller period in s (default 0.01)")
    plan.add_argument("--input-delay", type=float, default=0.0,
                      help="s from a sample to its command taking effect (at most the sample period)")
    plan.add_argument("--input-delay-from", type=Path, metavar="RUN",
                      help="the input delay measured in a hardware run: its summary.json or result folder")
    plan.add_argument("--speed", type=float, default=1.0, help="forward speed for the planar model, m/s")
    plan.add_argument("--thesis", action="store_true", help="the thesis's model (eq. 51) and gain (eq. 52)")
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.add_argument("-o", "--output", type=Path, metavar="DIR",
                      help="the folder for gains.yaml (the parameter file a scenario includes), design.json, "
                           "design.txt and design.png (default results/design_MODEL)")
    plan.add_argument("--component", default="controller", help="component name in the parameter file")
    plan.set_defaults(command=_design)

    roa = commands.add_parser("roa", help="largest initial lean the closed loop recovers from")
    roa.add_argument("model", nargs="?", help="reaction-wheel (default) or a scenario whose body parameters to use")
    roa.add_argument("--gain", help="K for u = -K x, e.g. --gain=-0.69882,-9.44084,-0.03164")
    roa.add_argument("--saturation", help="torque (the idealised limit) or back-emf (the motors at U_max; "
                     "default: both)")
    roa.add_argument("--motors", type=int, default=WHEEL_MOTORS, choices=range(1, 9), metavar="N",
                     help=f"NXT motors on the wheel, {STALL_TORQUE} N m each (default {WHEEL_MOTORS}, the robot's)")
    roa.add_argument("--tolerance", type=float, default=1e-4, help="bisection tolerance from rest, rad")
    roa.add_argument("--rates", type=int, default=9, metavar="N",
                     help="initial lean rates in the phase portrait's grid, from -W to W (default 9)")
    roa.add_argument("--max-rate", type=float, default=3.0, metavar="W", help="largest initial lean rate, rad/s "
                     "(default 3)")
    roa.add_argument("--boundary-tolerance", type=float, default=1e-3, metavar="TOL",
                     help="bisection tolerance of the portrait's edges, rad (default 1e-3)")
    roa.add_argument("--thesis", action="store_true", help="the thesis's gain (eq. 52)")
    roa.add_argument("--json", action="store_true", help="print JSON")
    roa.add_argument("--portrait", action="store_true", help="also the phase portrait: the recoverable set's "
                     "edges at --rates lean rates (a minute on two cores)")
    roa.add_argument("-o", "--output", type=Path, default=Path("results/roa"), metavar="DIR",
                     help="the folder for the portrait's roa.json, roa.txt and roa.png (default results/roa)")
    roa.set_defaults(command=_roa)

    study = commands.add_parser("study", help="design studies: wheel-position (thesis Fig. 5)")
    study.add_argument("name", choices=["wheel-position"])
    study.add_argument("--l2", default="-0.05:0.15:0.02", help="wheel heights START:STOP:STEP, m")
    study.add_argument("-o", "--output", type=Path, default=Path("results/wheel_position"))
    study.set_defaults(command=_study)

    ident = commands.add_parser("identify", help="identify a model from recorded data (thesis 3)")
    ident.add_argument("data", type=Path, help="a CSV with a header row (a result or HIL log)")
    ident.add_argument("--model", required=True, help="arx, greybox, pendulum, motor-stall or motor-no-load")
    ident.add_argument("--input", help="input column (arx, greybox: the motor voltage, e.g. motor.U; motor-stall: "
                                       "torque; motor-no-load: voltage)")
    ident.add_argument("--output-column", help="output column (arx: e.g. body.omega_W; pendulum: the swing angle "
                                               "or rate; motor-stall: voltage; motor-no-load: speed)")
    ident.add_argument("--gyro", default="gyro.counts", help="greybox: the gyro's column, in counts")
    ident.add_argument("--tacho", default="encoder.count", help="greybox: the tacho's column, in counts")
    ident.add_argument("--hil", metavar="COMPONENT", help="the data is a HIL log of this NXTRobot component (e.g. "
                       "robot): each sample at the moment it was taken, the voltage as commanded (greybox, "
                       "pendulum, motor-no-load, motor-stall)")
    ident.add_argument("--parameters", action="append", type=Path, metavar="FILE",
                       help="greybox, arx --physical: given parameters from a parameter file (what identify "
                            "writes, e.g. the motor curves' s1 and c1); repeatable, later files win")
    ident.add_argument("--set", action="append", metavar="NAME=VALUE", help="greybox, arx --physical: a given "
                       "parameter (m_B, m_W, k_e, k_t, R, L, ...); repeatable, wins over --parameters")
    ident.add_argument("--fit", help="greybox: the parameters to fit, comma-separated (default J_B,J_W,k_B,k_W,l_1)")
    ident.add_argument("--validation", type=Path, help="greybox: a second recording (the step) to validate on")
    ident.add_argument("--orders", help="ARX orders na,nb,nk (default: chosen by --criterion)")
    ident.add_argument("--criterion", default="mdl", help="arx: what chooses the orders, mdl (Rissanen's, the "
                       "default) or aic (Akaike's), as MATLAB's selstruc")
    ident.add_argument("--offset", action="store_true", help="arx: estimate the equation's constant c too (the "
                       "offset that detrending by the means leaves where the record's operating point is not "
                       "its means: without it, exact data need one order more)")
    ident.add_argument("--physical", help="arx: convert to J_B, J_W, k_B, l_1; the output measures "
                                          "wheel-speed or gyro-counts")
    ident.add_argument("--split", type=float, default=0.7, help="share of the data for identification")
    ident.add_argument("--every", type=int, default=1, help="use every n-th sample (default: all)")
    ident.add_argument("--g", type=float, default=G, help="gravitational acceleration (pendulum)")
    ident.add_argument("--inertia", type=float, help="J_B about the pivot, for the physical pendulum")
    ident.add_argument("--mass", type=float, help="total mass, for the physical pendulum")
    ident.add_argument("--component", help="component name in the parameter file (default: body for the pendulum, "
                                           "motor for the motor curves)")
    ident.add_argument("-o", "--output-folder", dest="output_dir", type=Path, help="report folder")
    ident.set_defaults(command=_identify)

    export = commands.add_parser("export-ssp", help="write a scenario as an SSP 1.0 package")
    export.add_argument("scenario", type=scenario_argument)
    export.add_argument("-o", "--output", type=Path, default=Path("."),
                        help="folder to write SCENARIO.ssp into (default: the current folder)")
    export.set_defaults(command=_export_ssp)

    sweep = commands.add_parser("sweep", help="run a scenario over a grid or a Monte-Carlo sample, on this machine's cores or a Dask cluster")
    sweep.add_argument("scenario", type=scenario_argument)
    sweep.add_argument("--grid", action="append", default=[], metavar="COMPONENT.VARIABLE=V1,V2,...")
    sweep.add_argument("--samples", type=int, help="Monte-Carlo: the number of runs")
    sweep.add_argument("--vary", action="append", default=[], metavar="COMPONENT.VARIABLE=normal:MEAN,STD",
                       help="Monte-Carlo distribution (normal:MEAN,STD or uniform:LOW,HIGH)")
    sweep.add_argument("--seed", type=int, default=1)
    sweep.add_argument("--figure", required=True, help="KIND:COMPONENT.VARIABLE, KIND peak, max, min, final or rms")
    sweep.add_argument("--scheduler", help="address of a Dask scheduler to run on (default: a process per core here)")
    sweep.add_argument("--serial", action="store_true", help="run in this process, one run after the other")
    sweep.add_argument("-o", "--output", type=Path, help="result folder (default: results/sweep_SCENARIO)")
    sweep.set_defaults(command=_sweep)

    twin = commands.add_parser("twin", help="serve a simulated NXT brick (nxt-server protocol) on 127.0.0.1",
                               argument_default=argparse.SUPPRESS)  # options left out: the twin's defaults
    twin.add_argument("--port", type=int, help="TCP port (0: any free one)")
    twin.add_argument("--link", choices=["usb", "bluetooth"], help="the link the brick reports and its typical latency")
    twin.add_argument("--latency", type=float, help="s per request (default: the link's typical)")
    twin.add_argument("--jitter", type=float, help="s, uniform on top of the latency")
    twin.add_argument("--drop-at", type=float, help="s after the first request: the link goes dead")
    twin.add_argument("--sensor-fault-at", type=float, help="s after the first request: sensor reads fail (0xDD)")
    twin.add_argument("--release-at", type=float,
                      help="s after the first request the stand lets go (default: at the first motor command)")
    twin.add_argument("--phi0", type=float, help="lean on the stand, rad (--hanging: from straight down)")
    twin.add_argument("--hanging", action="store_true", help="the robot hangs upside down from its frame, no "
                      "ground (identification)")
    twin.add_argument("--clamped", action="store_true", help="the body held on its stand throughout, the wheel "
                      "free (the motor curves)")
    twin.add_argument("--set", action="append", dest="parameters", type=_twin_parameter, metavar="COMPONENT.NAME=VALUE",
                      help="a plant parameter unlike our defaults, e.g. body.J_B=0.046 (components body, motor, "
                           "gyro, encoder); repeatable")
    twin.add_argument("--gyro-offset", type=float, help="gyro reading at rest, counts (default: the robot's)")
    twin.add_argument("--gyro-noise", type=float, help="gyro noise, counts (default: the robot's)")
    twin.add_argument("--gyro-drift", type=float, help="gyro offset random walk, counts after 1 s")
    twin.add_argument("--gyro-reversed", action="store_true", help="the gyro mounted the other way round")
    twin.add_argument("--b-reversed", action="store_true",
                      help="wheel motor B mounted mirrored to A (they fight): what `hil check` refuses")
    twin.add_argument("--battery", type=float, help="unloaded battery voltage, V")
    twin.add_argument("--idle-timeout", type=float, help="s of silence after which a client is closed")
    twin.add_argument("--keep-robot", action="store_true",
                      help="a new session finds the robot as the last left it (default: back on its stand)")
    twin.add_argument("--history", type=Path, default=None,
                      help="on exit, write the true lean and motor powers here (CSV)")
    twin.set_defaults(command=_twin)

    link = argparse.ArgumentParser(add_help=False)  # how to reach the brick: NXTRobot's parameters
    link.add_argument("--backend", choices=["socket", "usb", "bluetooth"], default="socket",
                      help="socket: nxt-server or the twin (default); usb; bluetooth")
    link.add_argument("--server-host", default="localhost", help="nxt-server host (socket)")
    link.add_argument("--server-port", type=int, default=2727, help="nxt-server port (socket)")
    link.add_argument("--brick-name", default="", help="the brick's name (socket and usb; default: any)")
    link.add_argument("--bluetooth-address", default="", help="the brick's address, 00:16:53:... (bluetooth)")
    link.add_argument("--timeout", type=float, default=2.0, help="s a reply may take (default 2)")
    hil = commands.add_parser("hil", help="the robot's brick: install the on-brick watchdog, check the robot, "
                          "its USB udev rule")
    actions = hil.add_subparsers(metavar="ACTION", required=True)
    watchdog = actions.add_parser("watchdog", parents=[link], help="upload the on-brick watchdog (hil/watchdog.rxe) "
                                  "and start it: the motors stop when the commands do")
    watchdog.set_defaults(command=_hil_watchdog)
    look = actions.add_parser("check", parents=[link], help="look the robot over on its stand (battery, firmware, "
                              "watchdog, gyro port and offset, timing, a short wheel spin: tacho and gyro signs)")
    look.add_argument("--gyro-port", type=int, default=1, choices=range(1, 5), help="the gyro's sensor port (1)")
    look.add_argument("--gyro-reversed", action="store_true", help="as robot.gyro_reversed=true")
    look.add_argument("--step", type=float, default=0.05, help="the run's step, s (default 0.05)")
    look.add_argument("--min-battery", type=float, default=6.5, help="V (default 6.5)")
    look.set_defaults(command=_hil_check)
    udev = actions.add_parser("udev", help="print the udev rule that lets the logged-in user and the plugdev group "
                              "use the brick on USB (hil/70-lego-nxt.rules; its install lines in its comments)")
    udev.set_defaults(command=_hil_udev)

    sim = commands.add_parser("simulate", help="simulate one FMU alone with fmpy, writing a CSV and plots")
    sim.add_argument("fmu", metavar="FMU", help="an FMU name or the path of a .fmu file")
    sim.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                     help="start value of a parameter, input or state (repeatable)")
    sim.add_argument("--stop-time", type=float, default=None, help="stop time in s (default: the FMU's)")
    sim.add_argument("--output-interval", type=float, default=1e-3,
                     help="communication step in s (default 0.001)")
    sim.add_argument("-o", "--output", type=Path, default=None,
                     help="result folder (default: results/FMU)")
    sim.set_defaults(command=_simulate)
    return parser


def _build_fmus(args) -> int:
    for path in build_all(args.output, force=args.force, carry_python=args.standalone):
        print(path)
    return 0


def _list_fmus(args) -> int:
    unknown = [name for name in args.names if name not in FMU_NAMES]
    if unknown:
        raise UserError(f"unknown FMU '{unknown[0]}'; the FMUs are {', '.join(FMU_NAMES)}")
    tables = []
    for name in args.names or FMU_NAMES:
        path = fmu_path(name)
        description, rows = describe(path)
        if args.markdown:
            tables.append(format_markdown(name, description, rows))
        else:
            tables.append(format_table(f"{name} ({path})", description, rows))
    print("\n\n".join(tables))
    return 0


def _design(args) -> int:
    from .design.command import run_design  # python-control loads only for this command
    return run_design(args)


def _roa(args) -> int:
    from .design.command import run_roa
    return run_roa(args)


def _study(args) -> int:
    from .design.command import run_study
    return run_study(args)


def _identify(args) -> int:
    from .identification.command import run_identify
    return run_identify(args)


def _export_ssp(args) -> int:
    from cosim.result_folder import make_folder
    from cosim.scenario import load_scenario
    from cosim.ssp import export_ssp
    from fmus.build import build_scenario_source
    if args.output.suffix in (".ssp", ".ssd") and not args.output.is_dir():
        raise UserError(f"-o {args.output}: -o names a folder (the package is FOLDER/SCENARIO.ssp); "
                        f"give -o {args.output.parent}")
    target = make_folder(args.output) / f"{load_scenario(args.scenario).name}.ssp"
    print(export_ssp(args.scenario, target, inputs_builder=build_scenario_source))
    return 0


def _sweep(args) -> int:
    from .sweep import grid_points, parse_figure, run_sweep, sample_points
    figure = parse_figure(args.figure)
    points = sample_points(args.samples, args.vary, args.seed) if args.samples else grid_points(args.grid)
    folder = args.output or Path("results") / f"sweep_{args.scenario.stem}"
    rows = run_sweep(args.scenario, points, figure, folder, args.scheduler, args.serial, plot=folder / "sweep.png",
                     monte_carlo=bool(args.samples))
    names = list(points[0])
    failed = [r for r in rows if r["status"] != "ok"]
    for row in failed:
        print(f"failed: {', '.join(f'{n}={row[n]}' for n in names)}: {row['error']}", file=sys.stderr)
    print(f"{len(rows) - len(failed)} runs done, {len(failed)} failed; {folder / 'sweep.csv'}, {folder / 'sweep.png'}")
    return 0


def _twin(args) -> int:
    import dataclasses
    import time
    from hil.twin import Twin, TwinSettings
    given = vars(args)
    if "parameters" in given:
        given["parameters"] = dict(given["parameters"])
    settings = TwinSettings(**{f.name: given[f.name] for f in dataclasses.fields(TwinSettings) if f.name in given})
    try:
        twin = Twin(settings).start()
    except OSError as error:
        raise UserError(str(error)) from None
    try:  # from the line on: whoever read it may press Ctrl-C at once
        print(f"simulated NXT brick on 127.0.0.1:{twin.port} ({settings.link}, {1000 * settings.latency:g} ms per "
              f"request); Ctrl-C stops it", flush=True)
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0
    finally:
        twin.stop()
        if args.history:
            twin.write_history(args.history)


def _twin_parameter(text: str) -> tuple:
    """``COMPONENT.NAME=VALUE`` as (name, number)."""
    name, _, value = text.partition("=")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: write COMPONENT.NAME=NUMBER, e.g. body.J_B=0.046") from None


def _hil_watchdog(args) -> int:
    from hil.link import where
    from hil.watchdog import TIMEOUT, NotStarted, install
    place = where(args.backend, args.server_host, args.server_port, args.bluetooth_address)
    with _brick(args, place) as brick:
        try:
            stopped = install(brick)
        except NotStarted as error:
            raise UserError(f"{error} ({place}); is the brick busy in a menu? Start watchdog.rxe on it by hand "
                            f"(My Files, Software files)") from None
    before = f" (in place of {stopped}, stopped)" if stopped else ""
    print(f"watchdog.rxe uploaded to the brick ({place}) and started{before}: it stops the motors "
          f"{TIMEOUT:g} s after the last command")
    return 0


def _hil_check(args) -> int:
    from hil.check import NotReady, check
    from hil.link import where
    place = where(args.backend, args.server_host, args.server_port, args.bluetooth_address)

    def say(name, finding):
        print(f"{name:<10}  {finding}", flush=True)
    with _brick(args, place) as brick:
        try:
            check(brick, args.timeout, args.gyro_port, args.gyro_reversed, args.step, args.min_battery, say)
        except NotReady as error:
            raise UserError(str(error)) from None
    say("ready", "the robot may balance with these settings")
    return 0


def _hil_udev(args) -> int:
    from importlib.resources import files
    print(files("hil").joinpath("70-lego-nxt.rules").read_text(), end="")
    return 0


@contextlib.contextmanager
def _brick(args, place):
    """The brick ``args`` name, through nxt-python; its refusals and a lost link in one line."""
    import nxt.error
    from hil.link import BrickMissing, connect
    try:
        brick = connect(args.backend, args.timeout, place, server_host=args.server_host,
                        server_port=args.server_port, name=args.brick_name, bluetooth_address=args.bluetooth_address)
    except BrickMissing as error:
        raise UserError(str(error)) from None
    try:
        yield brick
    except nxt.error.ProtocolError as error:
        raise UserError(f"the brick ({place}) refused: {error}") from None
    except OSError as error:  # a timeout, a closed socket
        raise UserError(f"lost the link to the brick ({place}): {error or type(error).__name__}") from None
    finally:
        with contextlib.suppress(OSError):  # a lost link cannot say goodbye
            brick.close()


def _run(args) -> int:
    from cosim import prepare
    from cosim.scenario import load_scenario
    if args.scenario is None:
        print(f"Shipped scenarios ({shipped_folder()}):")
        for path in sorted(shipped_folder().glob("*.yaml")):
            print(f"  {path.name:<32} {load_scenario(path).description}")
        return 0
    values = dict(_assignment(text) for text in args.set)
    out_dir = args.output or Path("results") / args.scenario.stem
    with prepare(args.scenario, stop_time=args.stop_time, algorithm=args.algorithm, output=args.output_variables,
                 input=args.input_file, until_interrupted=args.until_interrupted) as prepared:
        for warning in prepared.system.warnings:  # before anything moves
            print(f"warning: {warning}", file=sys.stderr)
        results = prepared.run(out_dir, set_values=values, mat=args.mat, plots=args.plots, timing=args.timing)
    summary = results.summary
    if summary["terminated_by"]:
        print(f"{summary['terminated_by']['message']}: the run ends there, as the FMU asks")
    mat = f" and {results.folder / summary['files']['mat']}" if summary["files"]["mat"] else ""
    print(f"{summary['rows']} rows in {results.csv}{mat}; {len(results.plots)} plots; "
          f"{summary['simulated_time_s']:g} s simulated in {summary['wall_time_s']:.2f} s "
          f"(real-time factor {summary['real_time_factor']:.1f})")
    if summary["real_time"]:
        print(f"{summary['real_time']['missed_deadlines']} of {summary['macro_steps']} macro steps missed their "
              f"deadline (experiment.max_missed_deadlines: {prepared.system.scenario.max_missed_deadlines:g})")
    return 0


def _assignment(text):
    """``COMPONENT.VARIABLE=VALUE``; the value stays text, typed by the FMU's modelDescription."""
    name, sep, value = text.partition("=")
    if not sep or "." not in name:
        raise UserError(f"--set {text}: write COMPONENT.VARIABLE=VALUE, e.g. --set body.phi_B=0.1")
    return name.strip(), value.strip()


def _validate(args) -> int:
    from cosim import prepare
    with prepare(args.scenario) as prepared:
        system = prepared.system
        if not system.real_time:  # every check a run makes before its first step
            prepared.check()
    for warning in system.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"{args.scenario}: valid; {len(system.components)} components, {len(system.connections)} "
          f"connections, {system.scenario.steps} steps of {system.scenario.step:g} s "
          f"({system.scenario.algorithm})" + ("; the hardware components are not initialised to check them"
                                              if system.real_time else ""))
    return 0


def _simulate(args) -> int:
    fmu = simulate.resolve_fmu(args.fmu)
    start_values = simulate.parse_assignments(fmu, args.set)
    out_dir = args.output or Path("results") / fmu.stem
    done = simulate.simulate(fmu, out_dir, start_values, args.stop_time, args.output_interval)
    print(f"{len(done.result)} rows written to {done.csv}; plot in {done.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
