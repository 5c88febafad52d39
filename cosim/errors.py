"""Errors the user can act on, and the reasons FMUs give for failing."""

import re


class UserError(Exception):
    """A problem in what the user asked for; the message is one line naming the fix."""


_PYTHON_EXCEPTION = re.compile(r"\w+(?:Error|Exception)\((['\"])(.*)\1\)", re.S)


class FmuLog:
    """Collects an FMU's log messages (an fmpy logger callback) to explain a failure."""

    def __init__(self):
        self.messages: list[tuple[int, str]] = []

    def __call__(self, environment, instance, status, category, message):
        self.messages.append((status, message.decode(errors="replace") if message else ""))

    def reason(self, since: int = 0, at_least: int = 1) -> str | None:
        """The first message from index ``since`` on with a status of at least ``at_least``
        (1 warning, 3 error): the cause, not its consequences; without pythonfmu's
        exception wrapping."""
        for status, message in self.messages[since:]:
            if status >= at_least:
                match = _PYTHON_EXCEPTION.search(message)
                return (match.group(2) if match else message.splitlines()[-1]).strip()
        return None
