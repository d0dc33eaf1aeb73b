"""The drive tests share the report tests' headless browser (``dump_dom``)."""

from report.conftest import dump_dom  # noqa: F401  (a fixture, used by name)
