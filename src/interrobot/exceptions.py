"""The package's one exception hierarchy.

Every error that interrobot raises on purpose derives from :class:`InterrobotError`, so a caller can
catch them all at once; each message names the offending value and what was expected.
"""

from sklearn.exceptions import NotFittedError as SklearnNotFittedError


class InterrobotError(Exception):
    """Base class of every error raised by interrobot."""


class InvalidParameterError(InterrobotError, ValueError):
    """A hyper-parameter or argument is outside its valid range."""


class MissingAbilityError(InvalidParameterError):
    """A learner lacks an ability (``learners.base.Ability``) that an initialisation or the
    analysis needs."""


class InvalidInputError(InterrobotError, ValueError):
    """Data passed in has the wrong shape, non-finite values or is otherwise unusable."""


class UnknownRobotError(InterrobotError, KeyError):
    """A robot name that is not in the registry; the message lists the valid names."""

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0]) if self.args else ""


class InvalidModelError(InterrobotError, ValueError):
    """An MJCF model is malformed or lacks what a Robot needs (site, hinges, torque limits)."""


class UnreachableTargetError(InterrobotError):
    """Inverse kinematics could not reach a task-space point."""


class VelocityLimitError(InterrobotError, ValueError):
    """A desired trajectory asks a joint for more speed than its limit (strict checks only)."""


class VelocityLimitWarning(UserWarning):
    """A desired trajectory asks a joint for more speed than its limit."""


class UnverifiedLogWarning(UserWarning):
    """A trial log older than logs naming their robot: rendered with a robot whose joint count
    and torque limits it matches, but not checked to be the robot that made it."""


class HealthWarning(UserWarning):
    """A learning run shows a sign that it cannot learn (``interrobot.health``): feed-forward
    ≈ 0 for a whole trial, queries far from all training data, time at the torque limit, a
    transfer map worse than the mean."""


class SimulationDivergedError(InterrobotError):
    """The physics became non-finite or MuJoCo raised a warning during a step."""


class NotFittedError(InterrobotError, SklearnNotFittedError):
    """A model was used before it was fitted (also scikit-learn's NotFittedError, so sklearn's
    tools recognise it)."""


class CorruptFileError(InterrobotError):
    """A stored file is unreadable, truncated, edited or does not match what it should hold."""


class OlderStoreFileError(CorruptFileError):
    """A store file written before store files named the run (or cache entry) they belong to:
    intact, but what it belongs to cannot be checked, so it is recomputed."""


class StaleRunError(InterrobotError):
    """A finished run in a store was made with other learner settings than this version gives
    the same run key (a changed default): it is neither reused nor overwritten."""


class RenderBackendError(InterrobotError):
    """Rendering cannot run: no headless OpenGL backend (EGL, OSMesa) or no video encoder; the
    message says what to install."""
