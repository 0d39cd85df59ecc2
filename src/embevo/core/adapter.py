"""The on-board driver, which turns a robot's control loop into evaluation slots, and the fitness.

A robot's main loop is: read sensors, ``outputs = adapter.step(readings, v, w)``, write
motors.
"""

# Each call first scores the move that has just happened (if it was made in an evaluation
# period): the measured speeds of that move and the readings it led to. Then, when a slot
# is complete, it tells the algorithm the slot's fitness and asks for the next genome.
# Finally it runs the controller on the readings and returns the motor outputs. A slot is
# `recovery_steps` unscored steps (the candidate drives the robot out of wherever the
# previous one left it) followed by `evaluation_steps` scored steps.
#
# The long explanations are comments, not docstrings: a board that compiles this `.py`
# holds every docstring on its heap while it does.

from embevo.core.online import check_choice, check_int


def obstacle_avoidance(translational, rotational, readings):
    """The fitness of one scored step (docs/algorithms.md section 5, after Nolfi & Floreano): ``V_t * (1 - V_r) * i``."""
    # `translational` and `rotational` are the speeds the robot actually moved, normalised
    # by their maxima (signed or not: their magnitude counts; clipped to 1, as measured
    # speeds can overshoot their nominal maximum with noise). `readings` are the normalised
    # distance readings (1 = nothing in range, 0 = touching) that the move led to; `i` is
    # the smallest of them, the reading of the sensor closest to an obstacle. It lives
    # here, beside its one user on a board, rather than in `fitness` (which re-exports
    # it): a module of its own would cost a board's heap its own overhead.
    nearest = 1.0
    for reading in readings:
        if reading < nearest:
            nearest = reading
    if nearest < 0.0:
        nearest = 0.0
    # |x| clipped to 1, written out: `abs` would turn -0.0 into 0.0 and change the bits.
    speed = -translational if translational < 0.0 else translational
    turn = -rotational if rotational < 0.0 else rotational
    return (1.0 if speed > 1.0 else speed) * (1.0 - (1.0 if turn > 1.0 else turn)) * nearest


class OnlineAdapter:
    """Drive `algorithm` (ask/tell) with `controller` (set_weights/forward), one step per call.

    recovery: "always" (a recovery period before every candidate, the default) or
      "reevaluation" (only before re-evaluations of the champion; an option the paper leaves open).
    """

    def __init__(
        self, algorithm, controller, *, recovery_steps=60, evaluation_steps=60, recovery="always"
    ):
        self.algorithm = algorithm
        self.controller = controller
        self.recovery_steps = check_int("recovery_steps", recovery_steps, 0)
        self.evaluation_steps = check_int("evaluation_steps", evaluation_steps, 1)
        self.recovery = check_choice("recovery", recovery, ("always", "reevaluation"))
        if controller.n_weights != algorithm.n_genes:
            raise ValueError(
                "controller needs %d weights but the algorithm has n_genes=%d"
                % (controller.n_weights, algorithm.n_genes)
            )
        self.phase = None  # "recovery" or "evaluation": the period of the last command
        self.last_event = None  # the event of the last completed slot
        self.last_fitness = None  # the fitness of the last completed slot
        self.slot_ended = False  # True when the last call completed a slot
        self.fitness = 0.0  # the running fitness of the current slot
        self.steps = 0  # calls so far
        self._slot_step = -1  # steps commanded in the current slot (-1: no slot yet)
        self._recovery_len = 0
        self._scoring = False  # was the last command an evaluation command?

    def step(self, readings, translational=0.0, rotational=0.0):
        """One control step: score the last move, close/open slots, return the motor outputs.

        readings: the normalised distance readings now (1 = nothing in range, 0 = touching).
        translational, rotational: the speeds actually moved since the last call,
          normalised by their maxima (their magnitude counts).
        """
        self.slot_ended = False
        if self._scoring:
            self.fitness += obstacle_avoidance(translational, rotational, readings)
            self._scoring = False
        slot_step = self._slot_step
        if slot_step < 0 or slot_step == self._recovery_len + self.evaluation_steps:
            algorithm = self.algorithm
            if slot_step >= 0:  # the slot is complete
                self.last_fitness = self.fitness
                self.last_event = algorithm.tell(self.fitness)
                self.slot_ended = True
            # The next slot (inline rather than a method of its own: a board's heap).
            self.controller.set_weights(algorithm.ask())
            if self.recovery == "always" or algorithm.candidate_kind == "reevaluation":
                self._recovery_len = self.recovery_steps
            else:
                self._recovery_len = 0
            self.fitness = 0.0
            slot_step = 0
        if slot_step < self._recovery_len:
            self.phase = "recovery"
        else:
            self.phase = "evaluation"
            self._scoring = True
        self._slot_step = slot_step + 1
        self.steps += 1
        return self.controller.forward(readings)

    def state_dict(self):
        """The adapter's and its algorithm's state as plain data (valid after any step)."""
        from embevo.core.checkpoint import state_dict

        return state_dict(self)

    @classmethod
    def from_state_dict(cls, state, controller, algorithm_classes):
        """Rebuild an adapter driving `controller`; `algorithm_classes` maps names to classes."""
        from embevo.core.checkpoint import from_state_dict

        return from_state_dict(cls, state, controller, algorithm_classes)
