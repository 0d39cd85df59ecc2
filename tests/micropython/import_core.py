# `import embevo.core` with nothing but embevo/__init__.py and embevo/core/ beside this script;
# prints which embevo modules that loaded, then reaches a name through the package.
import sys

import embevo.core  # noqa: F401 (the import is the test)

print("loaded", " ".join(sorted([name for name in sys.modules if name.startswith("embevo")])))
from embevo.core import RestartOnline  # noqa: E402 (on purpose after the first print)

print("algorithm", RestartOnline(seed=1).ask()[0])
