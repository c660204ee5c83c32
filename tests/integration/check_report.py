#!/usr/bin/env python3
"""Checks a `pretouch report` directory as a reader would meet it (standard library only).

usage: check_report.py REPORT_DIR DOM_FILE SCREENSHOT_PNG

REPORT_DIR is what `pretouch report` wrote; DOM_FILE is `chromium --dump-dom` of its index.html
(the page as the browser parsed it); SCREENSHOT_PNG is Chromium's screenshot of it. The test's
experiment is known: scenes coffee_press (with the published Table I row) and box, variants
default and no_probes (loop.max_probes=0), 2 trials each. Prints what it checked; exits 1 with
every problem found.
"""
import csv
import html.parser
import os
import struct
import sys
import urllib.parse
import zlib

SCENES = ["coffee_press", "box"]
VARIANTS = ["default", "no_probes"]
TRIALS = 2
OUTCOMES = ["grasped", "failed_grasp", "object_disturbed", "no_stable_grasp",
            "no_reachable_probe", "fault"]
# Colours the page draws solid fills in: the first two variants, and the stages every trial has.
VARIANT_RGB = {"default": (0x00, 0x72, 0xb2), "no_probes": (0xe6, 0x9f, 0x00)}
STAGE_RGB = {"capture": (0x4e, 0x79, 0xa7), "integrate": (0xa0, 0xcb, 0xe8),
             "priors": (0xff, 0xbe, 0x7d), "plan": (0x59, 0xa1, 0x4f)}

problems = []


def check(ok, what):
    if not ok:
        problems.append(what)
    return ok


class Node:
    def __init__(self, tag, attrs, parent):
        self.tag, self.attrs, self.parent, self.children = tag, dict(attrs), parent, []
        self.text = ""

    def classes(self):
        return self.attrs.get("class", "").split()

    def walk(self):
        yield self
        for c in self.children:
            yield from c.walk()

    def find(self, tag=None, cls=None):
        return [n for n in self.walk() if (tag is None or n.tag == tag)
                and (cls is None or cls in n.classes())]

    def all_text(self):
        return self.text + "".join(c.all_text() for c in self.children)


class Tree(html.parser.HTMLParser):
    VOID = {"meta", "br", "link", "img", "input", "hr", "col", "source", "wbr"}

    def __init__(self):
        super().__init__()
        self.root = Node("#root", [], None)
        self.cur = self.root

    def handle_starttag(self, tag, attrs):
        n = Node(tag, attrs, self.cur)
        self.cur.children.append(n)
        if tag not in self.VOID:
            self.cur = n

    def handle_startendtag(self, tag, attrs):
        self.cur.children.append(Node(tag, attrs, self.cur))

    def handle_endtag(self, tag):
        n = self.cur
        while n is not self.root and n.tag != tag:
            n = n.parent
        if n is not self.root:
            self.cur = n.parent

    def handle_data(self, data):
        self.cur.text += data


def parse(path):
    t = Tree()
    with open(path, encoding="utf-8") as f:
        t.feed(f.read())
    return t.root


def check_dom(report_dir, dom_path):
    root = parse(dom_path)
    check(not root.find("script"), "the page has a script")
    for n in root.walk():
        for k, v in n.attrs.items():
            if k in ("src", "href", "xlink:href") and v:
                check(urllib.parse.urlparse(v).scheme == "" and not v.startswith("//"),
                      f"<{n.tag} {k}={v}> reaches outside the report")
    check(not root.find("link") and not root.find("img") and not root.find("iframe"),
          "the page loads another resource")
    sections = root.find("section", "scene")
    check([s.attrs.get("id") for s in sections] == ["scene-" + s for s in SCENES],
          f"scene sections {[s.attrs.get('id') for s in sections]}, expected {SCENES}")
    for scene, sec in zip(SCENES, sections):
        charts = sec.find("svg", "success-rate")
        if not check(len(charts) == 1, f"{scene}: {len(charts)} success-rate charts"):
            continue
        chart = charts[0]
        bars = [b.attrs.get("data-variant") for b in chart.find("rect", "bar")]
        check(bars == VARIANTS, f"{scene}: success bars {bars}, expected {VARIANTS}")
        check(len(chart.find("g", "interval")) == len(VARIANTS) + (scene == "coffee_press"),
              f"{scene}: an error bar per variant (and the published row)")
        refs = chart.find("path", "reference")
        check(len(refs) == (1 if scene == "coffee_press" else 0),
              f"{scene}: {len(refs)} published markers")
        for cls in ("probes", "iterations"):
            h = sec.find("svg", cls)
            if not check(len(h) == 1, f"{scene}: {len(h)} {cls} histograms"):
                continue
            hbars = h[0].find("rect", "bar")
            check(sum(int(b.all_text().split(": ")[1].split()[0]) for b in hbars) ==
                  TRIALS * len(VARIANTS), f"{scene}: the {cls} histogram counts every trial")
            check({b.attrs.get("data-variant") for b in hbars} == set(VARIANTS),
                  f"{scene}: a {cls} bar of each variant")
            check(h[0].find("g", "legend"), f"{scene}: the {cls} histogram has a legend")
        # The variant without probes never probed: all its trials in the histogram's first bin.
        for b in sec.find("svg", "probes")[0].find("rect", "bar"):
            if b.attrs.get("data-variant") == "no_probes":
                check(b.all_text().endswith(" with 0 probes"),
                      f"{scene}: no_probes has a bar '{b.all_text()}'")
        stages = sec.find("svg", "stages")
        check(len(stages) == 1 and len({r.attrs.get("data-stage") for r in
                                        stages[0].find("rect", "segment")}) >= 4,
              f"{scene}: a stacked bar of the stages")
        tables = sec.find("table", "outcomes")
        if check(len(tables) == 1, f"{scene}: {len(tables)} outcome tables"):
            rows = [r.attrs.get("data-variant") for r in tables[0].find("tr")
                    if "data-variant" in r.attrs]
            check(rows == VARIANTS, f"{scene}: outcome rows {rows}")
            head = [th.all_text() for th in tables[0].find("th")]
            check(all(o in head for o in OUTCOMES), f"{scene}: outcome columns {head}")
    # Every link to a trial picture leads to a file beside the report.
    links = [a.attrs["href"] for a in root.find("a", "picture")]
    for link in links:
        target = os.path.join(report_dir, urllib.parse.unquote(link))
        check(os.path.isfile(target) and open(target).read(200).lstrip().startswith("<?xml"),
              f"link {link} does not lead to a trial picture")
    return len(links)


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def check_csv(report_dir, picture_links):
    summary = read_csv(os.path.join(report_dir, "summary.csv"))
    trials = read_csv(os.path.join(report_dir, "trials.csv"))
    check([(r["scene"], r["variant"]) for r in summary] ==
          [(s, v) for s in SCENES for v in VARIANTS], "summary.csv: a row per scene x variant")
    check(len(trials) == len(SCENES) * len(VARIANTS) * TRIALS,
          f"trials.csv: {len(trials)} rows")
    for r in summary:
        mine = [t for t in trials if t["scene"] == r["scene"] and t["variant"] == r["variant"]]
        grasped = sum(t["outcome"] == "grasped" for t in mine)
        name = f"summary.csv {r['scene']}/{r['variant']}"
        check(int(r["trials"]) == len(mine) == TRIALS, f"{name}: trials")
        check(int(r["successes"]) == grasped == int(r["grasped"]), f"{name}: successes")
        check(sum(int(r[o]) for o in OUTCOMES) == TRIALS, f"{name}: outcome counts")
        check(float(r["ci95_low"]) <= float(r["success_rate"]) <= float(r["ci95_high"]),
              f"{name}: interval")
        check(abs(float(r["mean_probes"]) - sum(int(t["probes"]) for t in mine) / TRIALS) < 1e-6,
              f"{name}: mean probes")
        check((r["reference_trials"] == "12") == (r["scene"] == "coffee_press"),
              f"{name}: published row")
    for t in trials:
        name = f"trials.csv {t['variant']}/{t['scene']}/{t['trial']}"
        check(t["outcome"] in OUTCOMES, f"{name}: outcome {t['outcome']}")
        if t["variant"] == "no_probes":
            check(t["probes"] == "0", f"{name}: probed with max_probes=0")
        if t["outcome"] == "grasped":
            check(t["picture"] == "", f"{name}: a grasped trial has a picture")
        elif t["picture"]:
            check(os.path.isfile(os.path.join(report_dir, t["picture"])),
                  f"{name}: picture {t['picture']} missing")
    pictures = sum(bool(t["picture"]) for t in trials)
    check(pictures == picture_links, f"{pictures} pictures in trials.csv, {picture_links} links")
    failed = sum(t["outcome"] != "grasped" for t in trials)
    # The test's premise: some trials fail, so links to their pictures are there to check.
    check(failed > 0 and pictures > 0, f"{failed} failed trials, {pictures} pictures: nothing "
          "to link (the experiment's seeds no longer give failures; choose others)")
    return failed, pictures


def png_pixels(path):
    """Width, height and the rows of an 8-bit RGB or RGBA PNG as bytes (no interlacing)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, idat, head = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            head = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, colour, _, _, interlace = head
    if depth != 8 or colour not in (2, 6) or interlace:
        raise ValueError(f"PNG depth {depth} colour type {colour} interlace {interlace}")
    bpp = 3 if colour == 2 else 4
    raw, stride = zlib.decompress(idat), w * bpp
    rows, prev = [], bytes(stride)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if f == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 255
        elif f == 2:
            line = bytearray((a + b) & 255 for a, b in zip(line, prev))
        elif f == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif f == 4:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b, c = prev[i], prev[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        prev = bytes(line)
        rows.append(prev)
    return w, h, bpp, rows


def check_screenshot(path):
    w, h, bpp, rows = png_pixels(path)
    check((w, h) == (1200, 3000), f"screenshot is {w}x{h}, expected 1200x3000")
    colours = set()
    for row in rows:
        for x in range(0, w * bpp, bpp):
            colours.add(bytes(row[x:x + 3]))
    want = dict(VARIANT_RGB, **STAGE_RGB)
    missing = [k for k, rgb in want.items() if bytes(rgb) not in colours]
    check(not missing, f"the screenshot has no pixel of the colour of {missing}")
    # A page of text alone has about a hundred (anti-aliased glyphs); the plots add hundreds more.
    check(len(colours) > 200, f"only {len(colours)} distinct colours in the screenshot")
    return len(colours)


def main():
    report_dir, dom, shot = sys.argv[1:4]
    links = check_dom(report_dir, dom)
    failed, pictures = check_csv(report_dir, links)
    colours = check_screenshot(shot)
    print(f"report: {len(SCENES)} scenes x {len(VARIANTS)} variants; {failed} trials did not "
          f"grasp, {pictures} linked to their picture; screenshot {colours} colours")
    for p in problems:
        print("FAIL:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
