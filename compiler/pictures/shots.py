"""The README's two pictures, made by the commands themselves and a headless Chromium.

    .venv/bin/python -m compiler.pictures.shots [DIR]      # DIR/report.png, DIR/view.png

The paper's example is compiled, its report written and opened from a file:// URL, and its view
started on a free port with the hold on show; each is photographed as a person would see it.
"""

from __future__ import annotations

import socket
import sys
import tempfile
from pathlib import Path

EXAMPLE = "examples/aluminium_frame.asm"
LABELS_S = 30.0
"""s the view is given to draw its labels before it is photographed."""


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def main(argv: list[str]) -> int:
    from compiler.pictures.browser import Browser, non_blank
    from compiler.pictures.cell import cell_from_analysis
    from compiler.pictures.report_html import write_report
    from compiler.pictures.serve import start
    from compiler.pipeline import compile_spec

    out = Path(argv[0] if argv else "docs")
    analysis, _, plan = compile_spec(EXAMPLE)
    with tempfile.TemporaryDirectory() as folder, Browser(width=1100, height=1250) as browser:
        report = Path(folder) / "report.html"
        write_report(plan, report)
        page = browser.load(report.as_uri(), ready=(
            "document.readyState === 'complete' && "
            "document.querySelectorAll('.plotly-graph-div .main-svg').length >= 5"))
        if page.errors or not non_blank(page.png):
            print(f"the report did not render: {page.errors}", file=sys.stderr)
            return 1
        (out / "report.png").write_bytes(page.png)
        server, _ = start(cell_from_analysis(plan, analysis), _port(), task="hold_lp")
        try:
            browser.width, browser.height = 1500, 800
            browser.call("Emulation.setDeviceMetricsOverride", width=1500, height=800,
                         deviceScaleFactor=1, mobile=False)
            url = f"http://127.0.0.1:{server.get_port()}/"
            view = browser.load(url, ready="document.body.innerText.includes('hold_lp')",
                                settle=3.0)
            # The software renderer's notice is about this machine, not the cell: close it.
            browser.evaluate("document.querySelectorAll('.mantine-Notification-closeButton, "
                             "button[aria-label=\"Close\"]').forEach(b => b.click())")
            view = browser.load(url, ready="document.body.innerText.includes('hold_lp')",
                                settle=3.0) if not non_blank(view.png) else view
            # The labels are drawn last, from a glyph atlas the software renderer builds
            # slowly (measured: 5-30 s on 2 busy cores); nothing in the page says when.
            browser.wait(LABELS_S)
            shot = browser.call("Page.captureScreenshot", format="png")
        finally:
            server.stop()
    import base64

    (out / "view.png").write_bytes(base64.b64decode(shot["data"]))
    print(f"wrote {out / 'report.png'} and {out / 'view.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
