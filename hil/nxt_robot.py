"""The NXT robot as an FMU: hardware in the loop through nxt-python.

In place of the plant group (motors, body, sensors) it has the same sensor-level
interface: the voltage of the reaction-wheel motors (ports A and B, geared together) and of
the drive motor (port C) in; the HiTechnic gyro's raw counts (sensor port 1), the wheel
motor's tacho count and the battery voltage out. Each step it

- sends power 100 U / battery voltage to A and B (and C), with the NXT's speed regulation
  off (the thesis: the motors' own PID must be off), in the fewest telegrams
  (:mod:`hil.link`: A and B together where the firmware allows, C only when it changes;
  answered one by one when a socket's server takes one telegram per read);
- reads the battery every ``battery_every`` steps;
- reads the tacho from A's output state, then the gyro with the direct input-value call
  (never nxt-python's sleeping ``get_valid_input_values``), its counts mirrored when
  ``gyro_reversed`` (a gyro mounted the other way round; ``singletrack hil check`` finds it).

With ``read_late`` the reads are timed to end a fifth of the step (``hil.link.RESERVE``)
before the step does, leaving the master its time, so the controller gets measurements
that much old rather than most of a step. At the start it times a few cycles; with
``check_period`` it refuses a step they do not fit, before any motor runs.

It connects at initialisation (:func:`hil.link.connect`: nxt-python's socket backend to
nxt-server or the simulated brick, USB, or Bluetooth by ``bluetooth_address``; every call
bounded by ``timeout``), refuses a brick whose on-brick watchdog (``hil/watchdog.nxc``,
``singletrack hil watchdog``) does not run unless ``require_watchdog`` is false, refuses a
battery below ``min_battery``, and stops the
motors whenever it stops: at termination, on a lost link (no answer within ``timeout``),
on any error. ``round_trip`` is the time the step's sensor telegrams took (its waiting
excluded); ``command_delay`` the time from the gyro read's request to the motor command of
the next step, computed from it: the loop's input delay, which a delay-aware design takes
(``singletrack design --input-delay-from RUN``); ``sample_interval`` the time between the
last two gyro reads. A BalanceController given both predicts each cycle with its own timing.
The brick samples a request when it arrives and acts on a command when it arrives; with the
same one-way time both ways, the delay from its sample to its motors is this difference of
send times. The master paces a run with this FMU to the wall clock (the FMU says so in its
VendorAnnotations).

The end of a run is said ahead, in the log (the master shows a hardware component's messages
as they come) and by the brick: at the start, when the run ends (the stop time the master
gives in fmi2SetupExperiment) and that a balancing robot falls then, its motors stopped, or,
with no stop time, that it goes on until Ctrl-C; in the last ``end_warning`` s a beep each second.

A row's time is its step's end, not the moment its sensors were read: for identification
each row also says what its step did, ``U_applied`` (the voltage the integer power sent puts on
A and B at the battery last read) sent at ``command_time``, and when the tacho and the gyro
were asked (``tacho_time``, ``gyro_time``), on the run's clock (0 at the first step's start,
as the master's real-time schedule counts); ``singletrack identify --hil`` fits on these.
"""

import logging
import math
import time

from pythonfmu import Boolean, Fmi2Variability, Integer
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from .protocol import UNPLUGGED_FROM, power_for, volts_for

BEEP = (880, 150)  # Hz, ms: the brick's count-down to the end of a run

try:  # inside the built FMU the plumbing is bundled beside this module (see fmus/build.py)
    from .plumbing import SingletrackSlave
except ImportError:  # imported from the source tree
    from fmus.plumbing import SingletrackSlave


class NXTRobot(SingletrackSlave):
    """The LEGO NXT single-track robot behind nxt-python."""

    description = "The NXT robot through nxt-python: motor voltages in, gyro and tacho counts out"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.04)
    real_time = True
    can_roll_back = False  # the robot cannot be put back where it was

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.string_parameter("backend", "socket", "nxt-python backend: socket (nxt-server or the twin), usb, "
                              "bluetooth")
        self.string_parameter("server_host", "localhost", "nxt-server host (socket backend)")
        self.integer_parameter("server_port", 2727, "nxt-server port (socket backend)", minimum=0, maximum=65535)
        self.string_parameter("brick_name", "", "the brick's name to look for (empty: any; socket and usb)")
        self.string_parameter("bluetooth_address", "", "the brick's Bluetooth address, 00:16:53:..: the "
                              "bluetooth backend connects to it, no discovery scan")
        self.integer_parameter("gyro_port", 1, "sensor port of the HiTechnic gyro", minimum=1, maximum=4)
        self.boolean_parameter("gyro_reversed", False, "the gyro is mounted the other way round: its counts "
                               "mirrored in the input's range, 1023 - raw (singletrack hil check says when)")
        self.parameter("timeout", 0.5, "s", "a reply later than this is a lost link", above=0.0)
        self.parameter("min_battery", 6.5, "V", "refuse to start below this battery voltage", minimum=0.0)
        self.integer_parameter("battery_every", 25, "read the battery every n steps", minimum=1)
        self.boolean_parameter("require_watchdog", True, "refuse to drive the motors unless the on-brick watchdog "
                               "runs (singletrack hil watchdog starts it); false: drive without it")
        self.boolean_parameter("check_period", True, "refuse at the start a step shorter than the cycle's "
                               "telegrams measured then (with the master's reserve); false: run late")
        self.parameter("end_warning", 3.0, "s", "the brick beeps once a second for this long before the stop time, "
                       "the first beep with a message: the motors stop then (0: no warning)",
                       minimum=0.0)
        self.boolean_parameter("coast", False, "at power 0 the motors float, their windings open (the free "
                               "swing: a braked wheel would swing with the body); false: braked. Every stop brakes")
        self.boolean_parameter("read_late", True, "read the sensors as late as the step allows (a fifth of it "
                               "left to the master): the shortest measurement-to-actuation delay")
        self.input("U", 0.0, "V", "voltage of the reaction-wheel motors (ports A and B)")
        self.input("U_drive", 0.0, "V", "voltage of the drive motor (port C)")
        discrete = dict(variability=Fmi2Variability.discrete)
        self.output("gyro_counts", None, "raw gyro reading, counts", kind=Integer, start=0, **discrete)
        self.output("encoder_count", None, "wheel motor tacho count, degrees", kind=Integer, start=0, **discrete)
        self.output("battery", "V", "battery voltage", start=0.0, **discrete)
        self.output("round_trip", "s", "time the last step's telegrams took", start=0.0, **discrete)
        self.output("command_delay", "s", "time from the last gyro reading's request to the motor command "
                    "computed from it (the loop's input delay)", start=0.0, **discrete)
        self.output("sample_interval", "s", "time between the last two gyro readings' requests", start=0.0,
                    **discrete)
        self.output("link_ok", None, "false once the link is lost", kind=Boolean, start=True, **discrete)
        # what identification needs of a real log (each row's describe the step that ended at its time)
        self.output("U_applied", "V", "voltage the step put on motors A and B: the integer power sent times the "
                    "battery voltage last read, over 100", start=0.0, **discrete)
        self.output("command_time", "s", "when the step's motor command was sent, on the run's clock (0 at the "
                    "first step's start)", start=0.0, **discrete)
        self.output("tacho_time", "s", "when the tacho reading was requested, on the run's clock (0: at the "
                    "start)", start=0.0, **discrete)
        self.output("gyro_time", "s", "when the gyro reading was requested, on the run's clock (0: at the "
                    "start)", start=0.0, **discrete)
        self._brick = None
        self._link = None  # how the cycle's telegrams go (hil.link)
        self._steps = 0
        self._read_time = 0.0  # s: how long reading the sensors takes, measured at the start and as it goes
        self._gyro_requested = 0.0  # perf_counter time of the last gyro read's request
        self._stop_time = None  # s, the run's end (None: it has none, it runs until stopped)
        self._next_beep = 0.0  # s before the end at which the next beep is due
        self._clock_zero = None  # perf_counter time of the run's time 0: the first step's start

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._stop_time = stop_time

    def initialize(self):
        import nxt.error
        from .link import BrickMissing, Link, connect, gyro_counts
        quiet = logging.getLogger("nxt")
        level, quiet.level = quiet.level, logging.CRITICAL  # nxt-python logs a traceback per failed try
        try:
            self._brick = connect(self.backend, self.timeout, self._where(), server_host=self.server_host,
                                  server_port=self.server_port, name=self.brick_name,
                                  bluetooth_address=self.bluetooth_address)
        except BrickMissing as error:
            self._broken = str(error)
            self.log(self._broken, Fmi2Status.error)
            return
        finally:
            quiet.setLevel(level)
        self._link = Link(self._brick)
        self._link.coast = self.coast
        gyro = self.gyro_port - 1
        try:
            self._link.start(self.timeout)
            problem = self.require_watchdog and self._link.watchdog_problem(self.instance_name)
            if problem:
                self._stop(problem)
                return
            self.battery = self._link.battery()
            if self.battery < self.min_battery:
                self._stop(f"battery {self.battery:.2f} V is below min_battery {self.min_battery} V; charge it")
                return
            self._link.set_gyro_mode(gyro)
            self._link.reset_tacho()
            self.encoder_count, raw, self._gyro_requested = self._link.measure(gyro)
            self.gyro_counts = gyro_counts(raw, self.gyro_reversed)
            self._read_time = self._link.read_time
            if raw >= UNPLUGGED_FROM:
                self._stop(f"no gyro on sensor port {self.gyro_port} (it reads {raw}, an open "
                           f"input); plug the HiTechnic gyro in there or set gyro_port")
                return
        except (OSError, nxt.error.ProtocolError) as error:
            self._stop(f"the brick ({self._where()}) failed at start: {error or type(error).__name__}")
            return
        self._next_beep = self.end_warning
        if self._stop_time is None:
            self.log("the run has no stop time: it goes on until Ctrl-C or SIGTERM, which stop the motors (a "
                     "balancing robot falls then: catch it)")
        else:
            self.log(f"the run ends at t={self._stop_time:g} s: the motors stop then, and a balancing robot falls: "
                     f"catch it (the brick beeps the last {self.end_warning:g} s; `singletrack run --until-interrupted` "
                     f"goes on until Ctrl-C)")

    def advance(self, time_point, step):
        import nxt.error
        from .link import RESERVE, gyro_counts
        if self._brick is None:
            raise RuntimeError(self._broken or "not connected")
        if self._steps == 0 and self.check_period:
            problem = self._link.budget_problem(step, self.instance_name)
            if problem:
                self._stop(problem)
                raise RuntimeError(problem)
        started = time.perf_counter()
        if self._clock_zero is None:
            self._clock_zero = started - time_point
        self.command_delay = started - self._gyro_requested
        try:
            battery = max(self.battery, 1.0)
            power = power_for(self.U, battery)
            self._link.drive(power, power_for(self.U_drive, battery))
            self.U_applied, self.command_time = volts_for(power, battery), started - self._clock_zero
            self._steps += 1
            if self._steps % self.battery_every == 0:  # before the sensors, which end the step
                self.battery = self._link.battery()
            if self._stop_time is not None and self._stop_time - time_point <= self._next_beep:
                self._count_down(time_point)
            if self.read_late:  # the reads end when the step leaves the master its reserve
                wait = started + (1.0 - RESERVE) * step - self._read_time - time.perf_counter()
                if wait > 0:
                    time.sleep(wait)
            reading = time.perf_counter()
            self.encoder_count, raw, requested = self._link.read(self.gyro_port - 1)
            self.tacho_time, self.gyro_time = reading - self._clock_zero, requested - self._clock_zero
            self.gyro_counts = gyro_counts(raw, self.gyro_reversed)
            self._read_time = 0.8 * self._read_time + 0.2 * (time.perf_counter() - reading)
        except nxt.error.ProtocolError as error:  # the brick answered, with an error status
            self._stop(f"the brick refused a request at t={time_point:g} s: {error or type(error).__name__}")
            raise RuntimeError(self._broken) from None
        except Exception as error:  # noqa: BLE001 (a timeout, a closed socket, a cut telegram: the link)
            self.link_ok = False
            self._stop(f"lost the link to the brick at t={time_point:g} s: {error or type(error).__name__}")
            raise RuntimeError(self._broken) from None
        self.sample_interval = requested - self._gyro_requested
        self._gyro_requested = requested
        self.round_trip = time.perf_counter() - reading

    def _count_down(self, time_point):
        """A beep for a whole second left of the last ``end_warning`` s; the first says why."""
        left = self._stop_time - time_point
        if self._next_beep == self.end_warning:  # the first
            self.log(f"t={time_point:g} s: the run ends in {left:.0f} s: the motors stop then, and a balancing robot "
                     f"falls: catch it")
        self._link.tone(*BEEP)
        self._next_beep = math.ceil(left) - 1

    def terminate(self):
        self._stop(None)

    def __del__(self):  # an importer that frees the instance without terminating it
        self._stop(None)

    def _where(self):
        from .link import where
        return where(self.backend, self.server_host, self.server_port, self.bluetooth_address)

    def _stop(self, reason):
        """Stop every motor (as well as the link allows), close the link, log the reason."""
        if reason:
            self._broken = reason
            self.log(reason, Fmi2Status.error)
        if self._brick is not None:
            self._link.coast = False  # a stop brakes
            try:
                self._link.drive(0, 0)
            except Exception:  # noqa: BLE001 (the link may be gone; nothing more to do)
                pass
            try:
                self._brick.close()
            except Exception:  # noqa: BLE001 (a dead link cannot say goodbye: drop the socket, so
                raw = getattr(self._brick._sock, "_sock", None)  # nxt-python's __del__ won't retry)
                if raw is not None:
                    raw.close()
                self._brick._sock = None
            self._brick = None
