"""Errors the user can act on, and the reasons FMUs give for failing."""

import re


class UserError(Exception):
    """A problem in what the user asked for; the message is one line naming the fix."""


class ConditionFailed(UserError):
    """The experiment failed: a ``fail_if`` condition held, or a real-time run missed more
    deadlines than its scenario allows."""


_PYTHON_EXCEPTION = re.compile(r"\w+(?:Error|Exception)\((['\"])(.*)\1\)", re.S)
_NAMED = re.compile(r"^\[([^\]]+)\] (.*)$", re.S)

#: Messages that name their instance ("[robot] ..."), from whichever logger received them:
#: pythonfmu 0.7 gives every pythonfmu FMU's messages to the last-instantiated FMU's logger.
_NAMED_MESSAGES: dict[str, list] = {}

#: Who is shown an instance's messages below error as they come (:meth:`FmuLog.show`).
_SHOWN: dict[str, object] = {}

#: How many messages all FMUs of the process have logged: message i carries number i, and a
#: mark (the count before some calls) selects the messages those calls logged.
LOGGED = [0]


class FmuLog:
    """Collects an FMU's log messages (an fmpy logger callback) to explain a failure."""

    def __init__(self, instance: str | None = None):
        self.instance = instance
        self.own: list[tuple[int, int, str]] = []  # (number, status, text)
        if instance is not None:
            _NAMED_MESSAGES[instance] = []
            _SHOWN.pop(instance, None)

    @property
    def messages(self) -> list:
        """This instance's messages: those naming it, else those its own logger received."""
        named = _NAMED_MESSAGES.get(self.instance) if self.instance is not None else None
        return named if named else self.own

    def show(self, say):
        """Hand this instance's messages below error (info, warnings) to ``say(text)`` as they come."""
        _SHOWN[self.instance] = say

    @staticmethod
    def mark() -> int:
        """A mark that :meth:`reason` can look from: the messages logged after now."""
        return LOGGED[0]

    def __call__(self, environment, instance, status, category, message):
        text = message.decode(errors="replace") if message else ""
        number, LOGGED[0] = LOGGED[0], LOGGED[0] + 1
        named = _NAMED.match(text)
        if named and named.group(1) in _NAMED_MESSAGES:
            instance, text = named.groups()
            _NAMED_MESSAGES[instance].append((number, status, text))
        else:
            instance = self.instance
            self.own.append((number, status, text))
        if status < 3 and instance in _SHOWN:
            _SHOWN[instance](text)

    def reason(self, since: int = 0, at_least: int = 1) -> str | None:
        """The first message logged from the mark ``since`` on with a status of at least
        ``at_least`` (1 warning, 3 error): the cause, not its consequences; without
        pythonfmu's exception wrapping."""
        for number, status, message in self.messages:
            if number >= since and status >= at_least:
                match = _PYTHON_EXCEPTION.search(message)
                return (match.group(2) if match else message.splitlines()[-1]).strip()
        return None
