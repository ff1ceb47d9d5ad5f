"""Error types shared by the whole package."""


class DfemInputError(ValueError):
    """Invalid user input: the message names the key, the value and what is allowed.

    It is a ``ValueError``, so API users can catch either; the command line turns it into
    one ``error:`` line on stderr and exit status 2.

    Parameters
    ----------
    key : str
        The scene key, option or object that is wrong (e.g. ``"mesh.zone_size"``).
    value : object
        The value given.
    allowed : str
        What is allowed instead, in words.
    """

    def __init__(self, key: str, value, allowed: str):
        self.key = key
        self.value = value
        self.allowed = allowed
        super().__init__(f"{key} = {value!r}: {allowed}")

    def __reduce__(self):
        # picklable with its three fields, so an input error raised in a sweep's worker
        # process (or on a dask worker) reaches the caller as itself, not as a broken pool
        return (type(self), (self.key, self.value, self.allowed))


def require(cond: bool, key: str, value, allowed: str) -> None:
    """Raise :class:`DfemInputError` unless ``cond`` holds."""
    if not cond:
        raise DfemInputError(key, value, allowed)


class InstabilityError(RuntimeError):
    """The explicit run went unstable (non-finite or runaway kinetic energy).

    Attributes: ``step`` (the step at which it was detected), ``block`` (the block with the
    largest velocity), ``state`` (the State at detection; histories stay on the solver).
    """

    def __init__(self, message: str, step: int, block: int, state=None):
        self.step = step
        self.block = block
        self.state = state
        super().__init__(message)

    def __reduce__(self):
        return (type(self), (self.args[0], self.step, self.block, self.state))
