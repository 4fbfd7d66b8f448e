"""pytest configuration: non-interactive matplotlib, and a temporary output folder."""

import matplotlib

matplotlib.use("Agg")
