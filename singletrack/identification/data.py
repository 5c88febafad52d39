"""Reading identification data: a CSV with a header row, checked before anything is fitted."""

from pathlib import Path

import numpy as np
from fmpy.util import read_csv

from cosim.errors import UserError


def load_columns(path: Path, columns: list, time_column: str | None = "time") -> dict:
    """The named columns as float arrays; refuses missing columns, NaN and uneven time steps."""
    path = Path(path)
    try:
        data = read_csv(str(path))
    except OSError as error:
        raise UserError(f"{path}: cannot read the data: {error.strerror}") from None
    except (ValueError, IndexError) as error:
        raise UserError(f"{path}: not a numeric CSV with a header row ({error})") from None
    names = list(data.dtype.names)
    wanted = ([time_column] if time_column else []) + list(columns)
    for name in wanted:
        if name not in names:
            raise UserError(f"{path}: no column '{name}'; the columns are {', '.join(names)}")
    result = {name: np.asarray(data[name], dtype=float) for name in wanted}
    for name, values in result.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise UserError(f"{path}: column '{name}' has NaN or Inf at row {bad[0] + 2}; clean or cut the data")
    if time_column:
        steps = np.diff(result[time_column])
        if steps.size == 0 or np.any(steps <= 0):
            raise UserError(f"{path}: the time column must increase")
        if np.ptp(steps) > 1e-6 * steps.mean():
            row = int(np.argmax(np.abs(steps - np.median(steps)))) + 2
            raise UserError(f"{path}: the time column is not uniform (first irregular step near row {row}); "
                            f"resample the data to a fixed step")
    return result


def sample_period(time: np.ndarray) -> float:
    return float(np.mean(np.diff(time)))


#: What a HIL log of NXTRobot holds for identification, by its output's name: each row's
#: describe the step that ended at the row's time (hil/nxt_robot.py).
HIL_OUTPUTS = {"voltage": "U_applied", "command_time": "command_time", "gyro": "gyro_counts",
               "gyro_time": "gyro_time", "tacho": "encoder_count", "tacho_time": "tacho_time"}


def load_hil(path: Path, component: str) -> dict:
    """The HIL log of the NXTRobot ``component`` from its first step on (row 0 holds the
    readings taken at the start, before the run's clock): 'time' (the rows'), 'voltage' (V,
    sent at 'command_time'), 'gyro' (counts, asked at 'gyro_time'), 'tacho' (degrees, asked
    at 'tacho_time'), the moments in s on the run's clock."""
    columns = {key: f"{component}.{name}" for key, name in HIL_OUTPUTS.items()}
    try:
        data = load_columns(path, list(columns.values()))
    except UserError as error:
        if "no column" not in str(error):
            raise
        raise UserError(f"{path}: not a HIL log of NXTRobot '{component}': it needs the columns "
                        f"{', '.join(columns.values())}; record them as scenarios/params/hil_identification.yaml "
                        f"does (or name the component: --hil NAME)") from None
    log = {"time": data["time"][1:], **{key: data[column][1:] for key, column in columns.items()}}
    for key in ("command_time", "gyro_time", "tacho_time"):
        if log[key].size < 2 or np.any(np.diff(log[key]) <= 0):
            raise UserError(f"{path}: column '{columns[key]}' must increase from row 3 on; is it a HIL run's log?")
    return log
