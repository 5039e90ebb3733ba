"""The self-contained HTML report of a reproduction: figures embedded, paper vs auvkit tables."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

from auvkit.errors import ConfigError
from auvkit.io.atomic import write_text

__all__ = ["build_report", "load_summary"]

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2rem auto;
max-width:1100px;color:#1b1f24;line-height:1.45;padding:0 1rem}
h1{font-size:1.7rem;margin-bottom:.2rem}
h2{border-bottom:2px solid #d0d7de;padding-bottom:.2rem;margin-top:2.2rem}
table{border-collapse:collapse;margin:.8rem 0;font-size:.9rem;display:block;overflow-x:auto;max-width:100%}
th,td{border:1px solid #d0d7de;padding:.3rem .55rem;
text-align:left;vertical-align:top}th{background:#f6f8fa}td.yes{background:#dafbe1}td.no{background:#ffebe9}
td.na{background:#f6f8fa}figure{margin:1rem 0}figure img{max-width:100%;border:1px solid #d0d7de}
figcaption{font-size:.85rem;color:#57606a}.meta{color:#57606a;font-size:.85rem}ul.notes li{margin:.3rem 0}
"""


def load_summary(out_dir: str | Path) -> dict[str, Any]:
    """Read ``summary.json`` of a reproduction folder."""
    path = Path(out_dir) / "summary.json"
    if not path.is_file():
        raise ConfigError(f"{out_dir}: no summary.json (run `auvkit reproduce --out {out_dir}` first)")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not valid JSON ({exc})") from None
    _check_summary(data, path)
    return data  # type: ignore[no-any-return]


def _check_summary(data: Any, path: Path) -> None:
    """Refuse a summary.json that ``auvkit reproduce`` did not write (one line, naming the key)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: not an auvkit summary (expected an object at the top level)")
    for key in ("claims", "experiments"):
        if not isinstance(data.get(key), list):
            raise ConfigError(f"{path}: not an auvkit summary ('{key}' must be a list)")
    claim_keys = ("name", "paper", "auvkit")
    for i, c in enumerate(data["claims"]):
        if not isinstance(c, dict) or any(k not in c for k in claim_keys):
            raise ConfigError(f"{path}: claims[{i}] needs the keys {', '.join(claim_keys)}")
    for i, e in enumerate(data["experiments"]):
        if not isinstance(e, dict) or "name" not in e or "title" not in e:
            raise ConfigError(f"{path}: experiments[{i}] needs the keys name and title")
        for key, kind in (("claims", list), ("figures", dict), ("tables", dict), ("notes", list)):
            if key in e and not isinstance(e[key], kind):
                raise ConfigError(f"{path}: experiments[{i}].{key} must be a {kind.__name__}")


def _holds_cell(holds: bool | None) -> str:
    if holds is True:
        return '<td class="yes">yes</td>'
    if holds is False:
        return '<td class="no">no</td>'
    return '<td class="na">n/a</td>'


def _claims_table(claims: list[dict[str, Any]], with_experiment: bool) -> str:
    head = "<tr>" + ("<th>experiment</th>" if with_experiment else "")
    head += "<th>claim</th><th>paper</th><th>auvkit</th><th>holds</th><th>note</th></tr>"
    rows = []
    for c in claims:
        r = "<tr>"
        if with_experiment:
            r += f"<td>{html.escape(str(c.get('experiment', '')))}</td>"
        r += (
            f"<td>{html.escape(str(c['name']))}</td><td>{html.escape(str(c['paper']))}</td>"
            f"<td>{html.escape(str(c['auvkit']))}</td>{_holds_cell(c.get('holds'))}"
            f"<td>{html.escape(str(c.get('note', '')))}</td></tr>"
        )
        rows.append(r)
    return f'<table class="claims">{head}{"".join(rows)}</table>'


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def _rows_table(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return ""
    cols = list(rows[0])
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(r.get(c, ''))}</td>" for c in cols) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _img(path: Path, caption: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (
        f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )


def build_report(out_dir: str | Path) -> Path:
    """Write ``out_dir/report.html`` from ``summary.json`` and the PNG files it lists."""
    out = Path(out_dir)
    s = load_summary(out)
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<title>auvkit: reproduction of Bandara et al.</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>auvkit: reproduction of “Modeling and Control Approach for a Complex-Shaped "
        "Underwater Vehicle”</h1>",
        f"<p class='meta'>auvkit {html.escape(str(s.get('auvkit_version', '')))} · "
        f"{html.escape(str(s.get('created', '')))} · wall time {s.get('wall_time_s', 0):.1f} s</p>",
        "<h2 id='claims'>The paper's claims against auvkit</h2>",
        _claims_table(s.get("claims", []), with_experiment=True),
    ]
    deviations: list[str] = []
    for exp in s.get("experiments", []):
        parts.append(f"<h2 id='{html.escape(exp['name'])}'>{html.escape(exp['title'])}</h2>")
        if exp.get("claims"):
            parts.append(_claims_table(exp["claims"], with_experiment=False))
        for tname, rows in exp.get("tables", {}).items():
            parts.append(f"<h3>{html.escape(tname)}</h3>{_rows_table(rows)}")
        for key, rel in sorted(exp.get("figures", {}).items()):
            path = out / rel
            if not path.is_file():
                raise ConfigError(f"{path}: figure listed in summary.json is missing")
            parts.append(_img(path, f"{key}: {exp['title']}"))
        if exp.get("notes"):
            parts.append("<h3>Deviations and notes</h3><ul class='notes'>")
            parts.extend(f"<li>{html.escape(n)}</li>" for n in exp["notes"])
            parts.append("</ul>")
            deviations.extend(f"{exp['title']}: {n}" for n in exp["notes"])
    parts.append("<h2 id='deviations'>All deviations from the paper</h2><ul class='notes'>")
    parts.extend(f"<li>{html.escape(d)}</li>" for d in deviations)
    parts.append("</ul>")
    # lets a headless browser (and a test) see that every figure decoded
    parts.append(
        "<script>window.addEventListener('load',function(){var n=0;document.querySelectorAll('img')"
        ".forEach(function(i){if(i.complete&&i.naturalWidth>0){n++;}});"
        "document.body.setAttribute('data-images-loaded',String(n));"
        "document.body.setAttribute('data-tables',String(document.querySelectorAll('table').length));});"
        "</script></body></html>"
    )
    return write_text(out / "report.html", "\n".join(parts))
