"""Start or join Ray for `--backend ray`: a cluster at RAY_ADDRESS, else a local Ray on loopback.

Ray has no authentication: whoever reaches its ports can run code as the user. A Ray that
embevo starts itself is therefore kept on 127.0.0.1 and without its dashboard (whose HTTP job
API runs any code sent to it). On Linux, Ray turns a loopback node address into the machine's
own address unless its cluster mode is off (`RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`, the mode Ray
uses on macOS and Windows); with it off, its GCS, raylet and worker servers bind to 127.0.0.1.
"""

from __future__ import annotations

import logging
import os
import signal
import sys

from embevo.errors import EmbevoError

CLUSTER_MODE_VARIABLE = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
NO_SIGNAL_HANDLER_VARIABLE = "RAY_DISABLE_FAILURE_SIGNAL_HANDLER"


def start_ray(jobs: int) -> None:
    """Join the cluster at RAY_ADDRESS, or start a local Ray on 127.0.0.1 with `jobs` CPUs."""
    joining = bool(os.environ.get("RAY_ADDRESS"))
    if not joining:
        # Read by Ray when it is imported, and inherited by the processes it starts.
        os.environ[CLUSTER_MODE_VARIABLE] = "0"
        # Ray's C++ handler of SIGTERM (and other signals) logs a stack and aborts: without
        # it, SIGTERM stops the command as Ctrl-C does and says how to go on.
        os.environ[NO_SIGNAL_HANDLER_VARIABLE] = "1"
    imported_before = "ray" in sys.modules
    try:
        import ray
    except ImportError:
        raise EmbevoError("--backend ray needs Ray: pip install 'embevo[ray]'") from None
    if ray.is_initialized():
        return
    if not joining and imported_before:
        _cluster_mode_off(ray)
        constants = getattr(getattr(ray, "_private", None), "ray_constants", None)
        if constants is not None and hasattr(constants, NO_SIGNAL_HANDLER_VARIABLE):
            setattr(constants, NO_SIGNAL_HANDLER_VARIABLE, True)
    if joining:
        ray.init(address="auto", logging_level=logging.ERROR, log_to_driver=False)
        return
    from embevo.experiment.lifecycle import reap_with_us

    reap_with_us()  # the local Ray's processes end with this one, however it ends
    # ray.init puts a Python handler of its own on SIGTERM (it exits at once, saying
    # nothing): ours is kept meanwhile and put back after.
    ours = signal.getsignal(signal.SIGTERM)
    utils = getattr(getattr(ray, "_private", None), "utils", None)
    theirs = getattr(utils, "set_sigterm_handler", None)
    if theirs is not None:
        utils.set_sigterm_handler = lambda handler: None
    try:
        ray.init(
            num_cpus=jobs,
            include_dashboard=False,
            logging_level=logging.ERROR,
            log_to_driver=False,
        )
    finally:
        if theirs is not None:
            utils.set_sigterm_handler = theirs
        signal.signal(signal.SIGTERM, ours)


def _cluster_mode_off(ray: object) -> None:
    """Turn cluster mode off in a Ray imported before `start_ray` set its variable."""
    constants = getattr(getattr(ray, "_private", None), "ray_constants", None)
    if constants is not None and hasattr(constants, "ENABLE_RAY_CLUSTER"):
        constants.ENABLE_RAY_CLUSTER = False
