#!/usr/bin/env python3
"""Regenerates the README's property table from `gst-inspect-1.0 sparsetracker`, so the table
always shows the element's real names, defaults, ranges and blurbs.

    GST_PLUGIN_PATH=target/release scripts/properties_table.py   # rewrites README.md in place
"""
import re
import subprocess
import sys

out = subprocess.run(["gst-inspect-1.0", "sparsetracker"], capture_output=True, text=True,
                     check=True).stdout
props = out.split("Element Properties:")[1].split("Element Signals:")[0]
rows = []
cur = None
for line in props.splitlines():
    m = re.match(r"^  ([a-z0-9-]+)\s+: (.*)$", line)
    if m:
        cur = {"name": m.group(1), "blurb": m.group(2), "type": "", "default": "", "range": "",
               "flags": ""}
        rows.append(cur)
        continue
    if cur is None:
        continue
    s = line.strip()
    if s.startswith("flags:"):
        cur["flags"] = s[len("flags:"):].strip()
    elif s.startswith("Enum "):
        cur["type"] = "enum"
        d = re.search(r'Default: \d+, "([^"]+)"', s)
        cur["default"] = d.group(1) if d else ""
    elif re.match(r"\(\d+\): ", s):
        nick = s.split(":", 1)[1].split("-")[0].strip()
        cur["range"] = (cur["range"] + ", " if cur["range"] else "") + nick
    elif cur["type"] == "" and s:
        t = s.split(".")[0]
        cur["type"] = {"Boolean": "bool", "Double": "double", "Unsigned Integer": "uint",
                       "Unsigned Integer64": "uint64", "String": "string", "Integer": "int",
                       "Unsigned Integer 64": "uint64"}.get(t, t)
        d = re.search(r"Default: (.*?)\s*$", s)
        cur["default"] = d.group(1).strip() if d else ""
        r = re.search(r"Range:\s*(\S+)\s*-\s*(\S+)", s)
        if r:
            cur["range"] = f"{r.group(1)} – {r.group(2)}"
skip = {"name", "parent"}
lines = ["| Property | Type | Default | Range | Meaning |", "|---|---|---|---|---|"]
for r in rows:
    if r["name"] in skip:
        continue
    blurb = r["blurb"].replace("|", "\\|").replace(" (takes effect at the next (re)initialisation)", " †")
    if "writable" not in r["flags"]:
        blurb += " (read-only)"
    lines.append(f"| `{r['name']}` | {r['type']} | {r['default']} | {r['range']} | {blurb} |")
lines.append("")
lines.append("† takes effect at the next (re)initialisation: a new target, a resize or a flush.")
table = "\n".join(lines)
readme = open("README.md").read()
begin, end = "<!-- properties:begin -->", "<!-- properties:end -->"
if begin not in readme:
    sys.exit("README.md has no property-table markers")
pre, rest = readme.split(begin, 1)
_, post = rest.split(end, 1)
open("README.md", "w").write(pre + begin + "\n" + table + "\n" + end + post)
print(f"wrote {len(rows) - len([r for r in rows if r['name'] in skip])} properties")
