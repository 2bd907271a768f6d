#!/usr/bin/env python3
"""Checks a nightly report (scripts/nightly_report.py) as a person would see
it: self-contained, every section present, every figure decoded by a real
browser, and a screenshot that is not blank.

    python scripts/check_report_in_browser.py report.html [--screenshot shot.png]
        [--against] [--install] [--chromium PATH]

1. Static checks of the HTML: every section id of the report (the list below,
   typed here, not read from the report; `changes` must hold its tables with
   --against) is present and every figure section holds at least one <img>
   (#floquet too with --floquet: a dataset with both stability models);
   every <img> src is a `data:image/...;base64,` URI; nothing refers outside
   the file (no `http:`/`https:`/`file:` URL, no <link>, no <script src>, no
   <iframe>/<object>/<embed>, no CSS url() or @import).
2. Headless Chromium (Debian's `chromium` package) loads the page with
   `--dump-dom` and a virtual-time budget: the page's inline script writes
   `data-images-loaded="k/n"` on <body> at the load event, k = images with
   `complete && naturalWidth > 0`; the check needs k = n = the number of <img>.
3. A screenshot (`--screenshot`, default next to the report) at 1280 px width:
   it must exist, be a PNG of that width and hold more than 64 distinct
   colours (a blank or error page has a handful).

With --install, a missing chromium is installed with apt-get when running as
root. When chromium is missing and cannot be installed (not root, no
network), steps 2-3 are skipped with a printed reason and exit status 3;
static failures exit 1; all passed, 0.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from html.parser import HTMLParser
from pathlib import Path

SECTIONS = ["summary", "levels", "ads33", "fragile", "poles", "floquet", "sensitivities", "ranking", "changes"]
FIGURE_SECTIONS = ["levels", "ads33", "poles", "sensitivities"]
CHANGE_IDS = ["changes-new-fail", "changes-added", "changes-removed", "changes-fixed", "changes-level",
              "changes-moved"]
SKIPPED = 3


class Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids: list[str] = []
        self.imgs: list[tuple[str, str | None]] = []  # (enclosing section id, src)
        self.section: str | None = None
        self.bad: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
        if tag == "section":
            self.section = a.get("id")
        if tag == "img":
            self.imgs.append((self.section, a.get("src")))
        if tag in ("link", "iframe", "object", "embed", "base"):
            self.bad.append(f"<{tag}> element")
        if tag == "script" and "src" in a:
            self.bad.append("<script src=…>")
        for k, v in a.items():
            if k in ("href", "src", "action", "srcset", "poster", "data") and v:
                if tag == "img" and k == "src" and v.startswith("data:image/"):
                    continue
                if k == "href" and v.startswith("#"):
                    continue
                self.bad.append(f"<{tag} {k}={v[:60]!r}>")

    def handle_endtag(self, tag):
        if tag == "section":
            self.section = None


def static_checks(text: str, against: bool, floquet: bool = False) -> tuple[list[str], int]:
    page = Page()
    page.feed(text)
    problems = list(page.bad)
    for s in SECTIONS:
        if s not in page.ids:
            problems.append(f"section #{s} missing")
    if against:
        problems += [f"#{i} missing (run with --against?)" for i in CHANGE_IDS if i not in page.ids]
    for s in FIGURE_SECTIONS + (["floquet"] if floquet else []):
        if not any(sec == s for sec, _ in page.imgs):
            problems.append(f"section #{s} has no figure")
    for sec, src in page.imgs:
        if not src or not re.match(r"data:image/(png|svg\+xml);base64,[A-Za-z0-9+/=]+$", src):
            problems.append(f"<img> in #{sec} is not a base64 data: URI ({(src or '')[:40]!r})")
    text_wo_data = re.sub(r"data:image/[a-z+]+;base64,[A-Za-z0-9+/=]+", "", text)
    for pat, what in ((r"https?://", "an http(s) URL"), (r"file:", "a file: URL"),
                      (r"url\s*\(", "a CSS url()"), (r"@import", "a CSS @import")):
        if re.search(pat, text_wo_data, re.I):
            problems.append(f"the page holds {what}")
    return problems, len(page.imgs)


def find_chromium(explicit: str | None, install: bool) -> tuple[str | None, str]:
    if explicit:
        return (explicit, "") if shutil.which(explicit) else (None, f"{explicit}: not found")
    for name in ("chromium", "chromium-browser"):
        if shutil.which(name):
            return shutil.which(name), ""
    if not install:
        return None, "chromium is not installed (pass --install to apt-get it)"
    if os.geteuid() != 0 or not shutil.which("apt-get"):
        return None, "chromium is not installed and this is not root with apt-get"
    t0 = time.perf_counter()
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for cmd in (["apt-get", "update", "-q"], ["apt-get", "install", "-y", "-q", "--no-install-recommends",
                                              "chromium"]):
        r = subprocess.run(cmd, capture_output=True, text=True, env=env)
        if r.returncode != 0:
            tail = (r.stderr or r.stdout).strip().splitlines()[-1:] or [""]
            return None, f"`{' '.join(cmd)}` failed ({r.returncode}): {tail[0]}"
    print(f"check_report_in_browser: installed chromium with apt-get in {time.perf_counter() - t0:.0f} s")
    return shutil.which("chromium"), ""


def chromium_args(exe: str, profile: str) -> list[str]:
    return [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--hide-scrollbars", f"--user-data-dir={profile}"]


def png_size_and_colours(path: Path) -> tuple[int, int, int]:
    import matplotlib.image as mpimg
    import numpy as np

    a = mpimg.imread(path)
    h, w = a.shape[:2]
    flat = (a[..., :3] * 255).astype(np.uint8).reshape(-1, 3)
    colours = np.unique(flat[:: max(1, flat.shape[0] // 200_000)], axis=0).shape[0]
    return w, h, colours


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("report", type=Path)
    p.add_argument("--screenshot", type=Path, help="PNG to write (default: REPORT with .png)")
    p.add_argument("--height", type=int, default=2400, help="screenshot height in px (default 2400)")
    p.add_argument("--against", action="store_true", help="the report was made with --against")
    p.add_argument("--floquet", action="store_true",
                   help="the dataset has Floquet and averaged poles: #floquet must hold a figure")
    p.add_argument("--install", action="store_true", help="apt-get install chromium if missing (root)")
    p.add_argument("--chromium", help="browser executable (default: chromium on the PATH)")
    args = p.parse_args()
    if not args.report.is_file():
        print(f"check_report_in_browser: {args.report}: no such file", file=sys.stderr)
        return 2
    text = args.report.read_text(encoding="utf-8")
    problems, n_img = static_checks(text, args.against, args.floquet)
    print(f"check_report_in_browser: {args.report}: {len(text.encode())} bytes, {n_img} figures, "
          f"{len(SECTIONS)} sections checked, {len(problems)} static problems")
    exe, why = find_chromium(args.chromium, args.install)
    if exe is None:
        for pr in problems:
            print(f"check_report_in_browser: FAIL: {pr}")
        print(f"check_report_in_browser: SKIPPED the browser checks: {why}")
        return 1 if problems else SKIPPED
    try:
        return browser_checks(args, exe, problems, n_img)
    except subprocess.TimeoutExpired as e:
        print(f"check_report_in_browser: FAIL: chromium did not finish within {e.timeout:.0f} s")
        return 1


def browser_checks(args, exe: str, problems: list[str], n_img: int) -> int:
    m = None
    url = args.report.resolve().as_uri()
    shot = args.screenshot or args.report.with_suffix(".png")
    with tempfile.TemporaryDirectory(prefix="report-chromium-") as profile:
        t0 = time.perf_counter()
        r = subprocess.run(chromium_args(exe, profile) + ["--virtual-time-budget=15000", "--dump-dom", url],
                           capture_output=True, text=True, timeout=180)
        t_dom = time.perf_counter() - t0
        m = re.search(r'data-images-loaded="(\d+)/(\d+)"', r.stdout)
        if r.returncode != 0 or not m:
            problems.append(f"chromium --dump-dom: exit {r.returncode}, no data-images-loaded marker "
                            f"({(r.stderr.strip().splitlines() or [''])[-1][:200]})")
        elif not (int(m.group(1)) == int(m.group(2)) == n_img and n_img > 0):
            problems.append(f"browser decoded {m.group(1)} of {m.group(2)} images (the HTML has {n_img})")
    with tempfile.TemporaryDirectory(prefix="report-chromium-") as profile:
        shot.unlink(missing_ok=True)
        t0 = time.perf_counter()
        r = subprocess.run(chromium_args(exe, profile) + [f"--screenshot={shot.resolve()}",
                                                          f"--window-size=1280,{args.height}", url],
                           capture_output=True, text=True, timeout=180)
        t_shot = time.perf_counter() - t0
    if not shot.is_file():
        problems.append(f"no screenshot written (chromium exit {r.returncode})")
    else:
        w, h, colours = png_size_and_colours(shot)
        print(f"check_report_in_browser: screenshot {shot}: {w}×{h} px, {colours} colours, "
              f"{shot.stat().st_size} bytes; dump-dom {t_dom:.1f} s, screenshot {t_shot:.1f} s"
              + (f", images loaded {m.group(0)}" if m else ""))
        if w != 1280 or colours <= 64:
            problems.append(f"screenshot looks blank ({w}×{h} px, {colours} colours)")
    for pr in problems:
        print(f"check_report_in_browser: FAIL: {pr}")
    if not problems:
        print("check_report_in_browser: ok")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
