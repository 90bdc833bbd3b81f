"""The exposure profile of one fault-free onboard localization: which files each deployment's
storage holds and for how long, how many bytes cross the serial line and when, and when the
runs, the comparison and the HBS's reboot happen. Fault times and targets are drawn from it
(plan.py), and the expected number of faults at flight rates follows from it.

    recorder = ProfileRecorder(system)     # samples the system every second of virtual time
    record = activity.run(on_step=recorder.step)
    profile = recorder.finish(record)
"""
from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

from Deployment.Sim.faults import rates
from Deployment.Sim.faults.sites import BOOT, COMPARE, LINE, RUN, SITES, STORAGE, Site, storage_site
from Fw.runtime import US_PER_S, seconds

SAMPLE_S = 0.25
# Steps whose files live for a fraction of a second (a small fetch's temporary file): sampled
# this often.
FINE_SAMPLE_S = {"Rce.heloManager.HELO_FETCH_FILE": 0.005}
# The steps the non-storage sites hang on (the activity's command names).
RUN_STEP = "Hbs.locLauncher.LOC_RUN"
COMPARE_STEP = "Hbs.locLauncher.LOC_COMPARE"
BOOT_STEP = "Rce.heloManager.HELO_POWER_CYCLE"


@dataclass
class Span:
    """A file present with one size from t0 to t1 (seconds since the activity began)."""
    deployment: str
    name: str
    site: str
    t0: float
    t1: float
    size: int

    @property
    def bit_seconds(self) -> float:
        return 8.0 * self.size * (self.t1 - self.t0)


@dataclass
class LineSlice:
    """Bytes one direction delivered between t0 and t1 ("up": RCE to HBS, "down": back)."""
    direction: str
    t0: float
    t1: float
    bytes: int


@dataclass
class StepSpan:
    index: int
    name: str
    start_s: float
    end_s: float


@dataclass
class Profile:
    duration_s: float
    steps: list[StepSpan] = field(default_factory=list)
    spans: list[Span] = field(default_factory=list)
    line: list[LineSlice] = field(default_factory=list)

    # ------------------------------------------------------------ serialisation
    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, doc: dict) -> "Profile":
        return cls(doc["duration_s"], [StepSpan(**s) for s in doc["steps"]],
                   [Span(**s) for s in doc["spans"]], [LineSlice(**s) for s in doc["line"]])

    # ------------------------------------------------------------------ windows
    def steps_named(self, name: str) -> list[StepSpan]:
        return [s for s in self.steps if s.name == name]

    def site_spans(self, site: Site) -> list[Span]:
        return [s for s in self.spans if s.site == site.name]

    def exposure(self, site: Site) -> float:
        """Bit-seconds (storage), bits carried (line), seconds (runs, comparison, boots)."""
        if site.kind == STORAGE:
            return sum(s.bit_seconds for s in self.site_spans(site))
        if site.kind == LINE:
            return 8.0 * sum(s.bytes for s in self.line)
        if site.kind == RUN:
            return sum(s.end_s - s.start_s for s in self.steps_named(RUN_STEP))
        if site.kind == COMPARE:
            return rates.COMPARE_EXPOSURE_S * len(self.steps_named(COMPARE_STEP))
        if site.kind == BOOT:
            return sum(s.end_s - s.start_s for s in self.steps_named(BOOT_STEP))
        raise ValueError(site.kind)

    def flight_faults(self, site: Site) -> float:
        """Expected faults at this site in one activity at the paper's rates."""
        exposure = self.exposure(site)
        if site.kind == STORAGE:
            return exposure * site.per_bit_s
        if site.kind == LINE:
            return exposure * rates.LINE_UPSET_PER_BIT
        if site.kind == RUN:
            return exposure * rates.HBS_SEU_PER_S * rates.RUN_EFFECT_SHARE
        if site.kind == COMPARE:
            return exposure * rates.HBS_SEU_PER_S
        return exposure * rates.HBS_SEU_PER_S * rates.BOOT_EFFECT_SHARE

    def stored_bits_at_start(self, site: Site) -> int:
        """Bits of the site's files already in storage when the activity begins (the program,
        the parameters, the seed, the panorama and the map): they sit there between uses too."""
        if site.kind != STORAGE:
            return 0
        return sum(8 * s.size for s in self.site_spans(site) if s.t0 <= 0.0)

    def flight_faults_between_uses(self, site: Site, interval_s: float) -> float:
        """Expected faults at this site per use if the files held at the activity's start are
        also upset during the `interval_s` they wait in storage between two uses (the
        pessimistic reading: the device upset at its per-bit rate while powered off too)."""
        return self.flight_faults(site) + self.stored_bits_at_start(site) * interval_s * site.per_bit_s

    def flight_table(self) -> dict[str, float]:
        return {site.name: self.flight_faults(site) for site in SITES}


class ProfileRecorder:
    """Samples a running system's storage and serial line every SAMPLE_S of virtual time and at
    each step of the activity."""

    def __init__(self, system, sample_s: float = SAMPLE_S):
        self.system = system
        self.sample_s = self.period_s = sample_s
        self.start_us: int | None = None
        self.open: dict[tuple[str, str], Span] = {}
        self.spans: list[Span] = []
        self.line: list[LineSlice] = []
        self.delivered = {"up": 0, "down": 0}
        self.t_last = 0.0
        self.timer = None
        # A file's site depends on its name only: looked up once per name, not at each of the
        # ~700 samples of an activity.
        self._site_of: dict[tuple[str, str], Site | None] = {}

    def step(self, step, index: int | None = None) -> None:
        """The activity's on_step hook: the first call starts the recording."""
        self.period_s = FINE_SAMPLE_S.get(step.name, self.sample_s)
        if self.start_us is None:
            self.start_us = self.system.runtime.now_us
            self.delivered = self._delivered()
            self._tick()
        else:
            self.sample()

    def _tick(self) -> None:
        self.sample()
        self.timer = self.system.runtime.after(seconds(self.period_s), self._tick)

    def _now_s(self) -> float:
        return (self.system.runtime.now_us - self.start_us) / US_PER_S

    def _delivered(self) -> dict[str, int]:
        link = self.system.link
        return {"up": link.a_to_b.stats.bytes_delivered, "down": link.b_to_a.stats.bytes_delivered}

    def sample(self) -> None:
        t = self._now_s()
        seen = {}
        site_of = self._site_of
        for deployment in ("Rce", "Hbs"):
            root = os.path.join(self.system.storage_root, deployment)
            for name, size in _files(root):
                key = (deployment, name)
                try:
                    site = site_of[key]
                except KeyError:
                    site = site_of[key] = storage_site(deployment, name)
                if site is not None:
                    seen[key] = (site.name, size)
        for key, span in list(self.open.items()):
            if key not in seen or seen[key][1] != span.size:
                span.t1 = t
                self.spans.append(self.open.pop(key))
        for key, (site, size) in seen.items():
            if key not in self.open:
                self.open[key] = Span(key[0], key[1], site, t, t, size)
        delivered = self._delivered()
        for direction in ("up", "down"):
            count = delivered[direction] - self.delivered[direction]
            if count > 0:
                self.line.append(LineSlice(direction, self.t_last, t, count))
        self.delivered = delivered
        self.t_last = t

    def finish(self, record) -> Profile:
        """The profile once the activity has ended (`record`: its ActivityRecord)."""
        if self.timer is not None:
            self.timer.cancel()
        self.sample()
        t = self._now_s()
        for span in self.open.values():
            span.t1 = t
            self.spans.append(span)
        self.open.clear()
        steps = [StepSpan(i, s.name, s.start_s, s.end_s) for i, s in enumerate(record.steps)]
        spans = [s for s in self.spans if s.t1 > s.t0 and s.size > 0]
        spans.sort(key=lambda s: (s.t0, s.deployment, s.name))
        return Profile(t, steps, spans, self.line)


def _files(root) -> list[tuple[str, int]]:
    """(storage name, size) of every file under a storage root that is neither a folder nor a
    symbolic link (a folder's symbolic link is not followed), in no particular order. One
    scandir per folder and one lstat per file: sampled ~700 times an activity, this walk is
    most of a profile's cost."""
    out = []
    folders = [(os.fspath(root), "")]
    while folders:
        folder, prefix = folders.pop()
        try:
            entries = os.scandir(folder)
        except OSError:                  # absent, or removed while the walk went on
            continue
        with entries:
            for entry in entries:
                try:
                    if entry.is_dir(follow_symlinks=False):
                        folders.append((entry.path, f"{prefix}{entry.name}/"))
                    elif not entry.is_symlink():
                        out.append((prefix + entry.name, entry.stat(follow_symlinks=False).st_size))
                except FileNotFoundError:
                    continue
    return out
