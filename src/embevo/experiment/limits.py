"""The documented limits of a plan that the commands' help states too (imports nothing, so
that `embevo --help` stays fast). A plan beyond them is refused before anything is written."""

MAX_SEEDS = 1_000  # root seeds of a sweep's cell or of a reproduce
MAX_CELLS = 1_000  # cells of a sweep's grid
MAX_EXPERIMENTS = 10_000  # cells x seeds: each is a folder with its own database
MAX_VALIDATION_TOP = 10**6  # validation.top, validate --top: entries x poses x steps are run
