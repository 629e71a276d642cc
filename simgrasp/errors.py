"""The project's exceptions: user-facing ones (the CLI prints them as one line, never a traceback) and the
physics' own, here so that any layer can raise or catch them without importing the simulator."""


class SimgraspError(Exception):
    """An error caused by bad input (a file, an argument, a checkpoint), reported in one line."""


class PolicyError(Exception):
    """A policy (a user's detector) raised or returned something that is not a valid grasp.

    Not bad input to the command: the trial is recorded with status ``policy_error``
    and the run goes on.
    """


class SimulationError(RuntimeError):
    """NaN or instability in the physics (caught by :meth:`simgrasp.simulation.Cell.execute`)."""
