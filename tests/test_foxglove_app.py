"""dock_viz's layout file in a Foxglove app, on a live graph: every panel opens and draws.

The app is Foxglove Studio 1.48, the browser build of `@foxglove/studio-base` (npm, MPL-2.0),
the last Foxglove app published as a package; tests/foxglove_app mounts it as its web build
does, with the installed layout file as its one layout, and `make setup` installs it with
`npm ci`. Headless Chromium (Debian's `chromium`) runs it, driven by Playwright. The graph is
sim.launch.xml's with `foxglove:=true`: simulator, perception, learner and foxglove_node.

Two things stand between Studio 1.48 and today's foxglove-sdk server, and the test bridges them
the way newer apps do, changing nothing in what the app receives:

- The subprotocol's name: the SDK serves `foxglove.sdk.v1`, Studio 1.48 asks for
  `foxglove.websocket.v1`. Foxglove says the two are the same protocol under two names
  (lichtblick-suite/lichtblick#819 added the new name beside the old for that reason). A relay
  in this test accepts the old name and passes every frame unchanged to the server.
- The lens: Studio 1.48's Image panel knows no fisheye calibration (`kannala_brandt`), so the
  simulator runs its webcam (`plumb_bob`) here, from the Fig. 5 world's starts. That panel is
  also its first version (its own settings mark most of it "not yet implemented"): it draws
  the image small in the middle of the panel (later versions fit it to the panel; not checked
  here), and it keeps showing the first picture it decoded. The test checks that each Image
  panel draws its image, not the size, and opens the page again when that first picture
  lacks the square.

What is checked, on a screenshot of the page and its text: the 3D panel draws the scene from
above, each image panel the camera's picture (the orange square among grey), each plot its
series (both colours where there are two), the trial events panel a trial event, and no panel
reports an error.
"""

from __future__ import annotations

import asyncio
import functools
import http.server
import json
import os
import pathlib
import shutil
import threading
import time
import urllib.parse

import cv2
import numpy as np
import pytest
from websockets.asyncio.client import connect
from websockets.asyncio.server import serve

from dock_sim.launch_xml import find_package_share
from graph_harness import free_port, Graph, ROOT

APP_DIR = ROOT / 'tests' / 'foxglove_app'
CHROMIUM = shutil.which('chromium')
# Chromium as root in a container, with no network beyond loopback (background services off).
CHROMIUM_ARGS = ['--no-sandbox', '--disable-gpu', '--disable-background-networking',
                 '--disable-component-update', '--disable-sync', '--no-first-run']
SERIES_BLUE = (226, 152, 78)   # BGR of the plots' first series (#4e98e2)
SERIES_ORANGE = (76, 117, 245)  # BGR of their second (#f5754c)
TOOLBAR_PX = 30
"""Height of a panel's title bar, left out of what the panel draws."""
RELOAD_AFTER_LOOKS = 8
"""Looks after which an Image panel still lacking its square has the page opened again.

Studio 1.48's Image panel keeps showing the first picture it decoded (seen here: 40 looks over
120 s byte for byte the same while the robot turned), so a first picture taken as a trial
ended, the square out of view, lacks the square for good; a new page decodes a new one.
"""


def _missing_app() -> str | None:
    if CHROMIUM is None:
        return 'no chromium on PATH (Debian: apt-get install chromium)'
    if not (APP_DIR / 'node_modules' / '@foxglove' / 'studio-base').is_dir():
        return f'no Foxglove Studio in {APP_DIR}/node_modules (make setup runs npm ci there)'
    try:
        import playwright  # noqa: F401, PLC0415 (checked, not used, here)
    except ImportError:
        return 'no playwright in the venv (make setup installs it)'
    return None


@pytest.fixture(scope='module', autouse=True)
def _foxglove_app() -> None:
    missing = _missing_app()
    if missing is None:
        return
    if os.environ.get('CI'):
        pytest.fail(f'the Foxglove app test cannot run in CI: {missing}')
    pytest.skip(missing)


class SubprotocolRelay:
    """A `foxglove.websocket.v1` server passing each frame unchanged to a `foxglove.sdk.v1` one.

    Both names are one protocol, so nothing is translated.
    """

    def __init__(self, upstream: str) -> None:
        self.upstream = upstream
        self.port = free_port()
        self._loop = asyncio.new_event_loop()
        self._stop: asyncio.Future[None] | None = None
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._loop.run_until_complete,
                                        args=(self._serve(),), daemon=True)
        self._thread.start()
        if not self._ready.wait(10.0):
            raise RuntimeError('the relay did not start')

    async def _serve(self) -> None:
        self._stop = self._loop.create_future()
        async with serve(self._relay, '127.0.0.1', self.port, max_size=None,
                         subprotocols=['foxglove.websocket.v1']):
            self._ready.set()
            await self._stop

    async def _relay(self, client) -> None:
        async with connect(self.upstream, subprotocols=['foxglove.sdk.v1'], max_size=None,
                           open_timeout=10) as server:
            async def pump(source, sink) -> None:
                async for frame in source:
                    await sink.send(frame)
            tasks = [asyncio.ensure_future(pump(client, server)),
                     asyncio.ensure_future(pump(server, client))]
            await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in tasks:
                task.cancel()

    def close(self) -> None:
        if self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set_result, None)
        self._thread.join(10.0)


class _AppHandler(http.server.SimpleHTTPRequestHandler):
    """tests/foxglove_app's files, and the installed layout as layout.json."""

    layout: pathlib.Path

    def translate_path(self, path: str) -> str:
        if urllib.parse.urlsplit(path).path == '/layout.json':
            return str(self.layout)
        return super().translate_path(path)

    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 (the base's name)
        pass


def _serve_app(layout: pathlib.Path) -> http.server.ThreadingHTTPServer:
    handler = type('Handler', (_AppHandler,), {'layout': layout})
    server = http.server.ThreadingHTTPServer(
        ('127.0.0.1', 0), functools.partial(handler, directory=str(APP_DIR)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def _near(image: np.ndarray, bgr: tuple[int, int, int], tolerance: int = 40) -> int:
    return int(np.count_nonzero(np.all(np.abs(image.astype(int) - bgr) <= tolerance, axis=2)))


def _colourful(image: np.ndarray) -> int:
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    return int(np.count_nonzero((hsv[:, :, 1] > 90) & (hsv[:, :, 2] > 90)))


def _orange(image: np.ndarray) -> int:
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    return int(np.count_nonzero((hsv[:, :, 0] >= 5) & (hsv[:, :, 0] <= 20)
                                & (hsv[:, :, 1] > 120) & (hsv[:, :, 2] > 90)))


SERIES_COLOURS = (SERIES_BLUE, SERIES_ORANGE)


def _panel_findings(page, config_by_id: dict[str, dict]) -> dict[str, str]:
    """What each of the layout's panels lacks, by panel id ('' when it draws all it should)."""
    panels = page.evaluate("""() => [...document.querySelectorAll(
            '[data-testid^="panel-mouseenter-container "]')].map(p => {
        const r = p.getBoundingClientRect();
        return {id: p.dataset.testid.split(' ')[1], text: p.innerText,
                x: r.x, y: r.y, width: r.width, height: r.height};
    })""")
    shot = cv2.imdecode(np.frombuffer(page.screenshot(), np.uint8), cv2.IMREAD_COLOR)
    findings = {}
    for panel in panels:
        config = config_by_id.get(panel['id'])
        if config is None:
            continue
        kind = panel['id'].split('!')[0]
        x, y = round(panel['x']), round(panel['y']) + TOOLBAR_PX
        body = shot[y:round(panel['y'] + panel['height']), x:round(panel['x'] + panel['width'])]
        lacks = []
        if 'error' in panel['text'].lower() or 'unknown panel' in panel['text'].lower():
            lacks.append(f'reports {panel["text"]!r}')
        if kind == '3D':
            coloured = _colourful(body)
            if coloured < 300:
                lacks.append(f'no scene ({coloured} coloured pixels)')
        elif kind == 'Image':
            orange = _orange(body)
            if orange < 10:
                lacks.append(f'no image ({orange} orange pixels)')
        elif kind == 'Plot':
            for path, bgr in zip(config['paths'], SERIES_COLOURS):
                near = _near(body, bgr)
                if near < 400:
                    lacks.append(f'no {path["value"]} ({near} pixels of its colour)')
        elif kind == 'RawMessages':
            if 'outcome' not in panel['text']:
                lacks.append('no trial event')
        else:
            lacks.append(f'a panel type this test cannot check: {kind}')
        findings[panel['id']] = '; '.join(lacks)
    return findings


def test_the_layout_opens_in_foxglove_studio_and_every_panel_draws(
        graph: Graph, tmp_path: pathlib.Path) -> None:
    from playwright.sync_api import sync_playwright  # noqa: PLC0415 (checked by the fixture)

    port = free_port()
    # The Fig. 5 world's starts (0.6-1.5 m, bearing within 15 deg): every trial starts with the
    # square in the webcam's view and near enough to show in Studio 1.48's small picture.
    params = graph.params_file('sim.yaml', sim={'camera': 'webcam', 'start_preset': 'vicinity'})
    nodes = graph.launch('sim.launch.xml', real_time_factor=2.0, params_file=params,
                         foxglove=True, foxglove_port=port)
    assert 'foxglove' in nodes, sorted(nodes)
    graph.wait_for_topics(['dock/observation', 'dock/trial', 'cmd_vel'], timeout_s=60.0)

    layout = find_package_share('dock_viz') / 'config' / 'dock.foxglove-layout.json'
    config_by_id = json.loads(layout.read_text())['configById']
    assert len(config_by_id) >= 7
    relay = SubprotocolRelay(f'ws://127.0.0.1:{port}')
    server = _serve_app(layout)
    ws = urllib.parse.quote(f'ws://127.0.0.1:{relay.port}', safe='')
    url = (f'http://127.0.0.1:{server.server_port}/index.html'
           f'?ds=foxglove-websocket&ds.url={ws}&layoutId=dock')
    errors: list[str] = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={'width': 1600, 'height': 1000})
            page.on('pageerror', lambda e: errors.append(str(e)))
            page.goto(url)
            # A panel has drawn once one look found all it should; the camera need not face
            # the square in the same look as the plots have both series.
            lacking = dict.fromkeys(config_by_id, 'never shown')
            looks_since_load = 0
            deadline = time.monotonic() + 180.0
            while lacking and time.monotonic() < deadline:
                if (looks_since_load >= RELOAD_AFTER_LOOKS
                        and any(panel_id.startswith('Image') for panel_id in lacking)):
                    page.reload()
                    looks_since_load = 0
                graph.spin_for(2.0)
                looks_since_load += 1
                for panel_id, lacks in _panel_findings(page, config_by_id).items():
                    if panel_id in lacking:
                        lacking[panel_id] = lacks
                        if not lacks:
                            del lacking[panel_id]
            page.screenshot(path=str(tmp_path / 'foxglove.png'))
            browser.close()
    finally:
        server.shutdown()
        relay.close()
    assert not lacking, (f'{lacking}; the page: {tmp_path / "foxglove.png"}; '
                         f'page errors: {errors}\n{graph.logs()}')
    assert not errors, errors
