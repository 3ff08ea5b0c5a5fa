"""rolecast's one version: what `rolecast --version` prints, what every reachability cache key
holds, and what pyproject.toml builds the package as."""

__version__ = "0.1.0"
