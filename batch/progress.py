"""The sweep's progress bar: its fraction and time left weighted by each run's expected cost."""

from __future__ import annotations

from collections.abc import Iterable

from tqdm import tqdm

from batch.cost import expected_cost
from batch.sweep import RunSpec

BAR_FORMAT = "{percentage:3.0f}%|{bar}| {desc} [{elapsed}<{remaining}]"


class Progress:
    """A tqdm bar over the expected cost of the runs to do, with the runs counted beside it."""

    def __init__(self, specs: Iterable[RunSpec], disable: bool = False) -> None:
        self.costs = {spec.key: expected_cost(dict(spec.params)) for spec in specs}
        self.done = 0
        self.failed = 0
        # smoothing=0: the rate is the whole elapsed time's, which the costs make comparable
        self.bar = tqdm(
            total=sum(self.costs.values()),
            desc=self._counts(),
            disable=disable,
            smoothing=0,
            bar_format=BAR_FORMAT,
            dynamic_ncols=True,
        )

    def advance(self, key: str, failed: bool) -> None:
        """One run finished (or failed): move the bar by its expected cost."""
        if failed:
            self.failed += 1
        else:
            self.done += 1
        self.bar.set_description_str(self._counts(), refresh=False)
        self.bar.update(self.costs[key])

    def _counts(self) -> str:
        return f"{self.done + self.failed}/{len(self.costs)} runs, {self.failed} failed"

    def close(self) -> None:
        """Leave the bar where it stands."""
        self.bar.close()
