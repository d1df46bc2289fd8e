import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

# Tests refer to bundled problem files by their repository-relative paths.
os.chdir(Path(__file__).resolve().parents[1])
