// Drive one notebook through a real JupyterLab in headless Debian chromium.
//
// Usage:
//   node tools/lab_browser.mjs --base http://127.0.0.1:PORT --token TOKEN \
//        --notebook 00_tour.ipynb --out DIR [--timeout 240] [--open-timeout 90]
//
// The JupyterLab server must run with --LabApp.expose_app_in_browser=True so that the page
// exposes `window.jupyterapp`. The script opens the notebook, runs every cell with JupyterLab's
// command `notebook:run-all-cells` (what the Run menu's "Run All Cells" entry calls; commands
// keep their ids across releases while menu wording moves), waits until the kernel is idle and
// every code cell has executed, then records
//   - each code cell's outputs (type, error name and value),
//   - every viewer in an output area (a <canvas>, an <img> or an <iframe>, e.g. pyvista's
//     trame viewer) as a PNG screenshot,
//   - the first interactive viewer before and after a mouse drag across it (turning it),
//   - for the first ipywidgets slider and the first dropdown of each cell: the viewers
//     before and after moving the slider (a mouse drag of its handle) or picking another
//     option, with the kernel's status changes and any dialog that opened.
// It writes DIR/report.json (read by tests/browser/test_lab.py, which judges the pixels) and
// the screenshots next to it. When a step fails, report.failure names the JupyterLab version
// and what the script waited for, and DIR/failure.png shows the page at that moment.
// Exit status: 0 when the report was written, 1 otherwise.
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
// SwiftShader gives headless chromium a software WebGL, which vtk.js (trame's client view)
// needs; the other flags keep the browser from reaching out to the network.
const CHROMIUM_ARGS = [
  '--headless',
  '--no-sandbox',
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--disable-dev-shm-usage',
];
// Tall enough that a tall figure fits in the notebook panel and is not cut off by the status bar.
const VIEWPORT = { width: 1280, height: 1400 };
// A viewer draws something when more than this share of the middle of its picture is off
// the most common colour there (MIN_DRAWN_SHARE in tests/browser/test_lab.py).
const MIN_DRAWN_SHARE = 0.01;
// Elements in an output area that show a picture.
const VIEWER_SELECTOR = '.jp-OutputArea-output canvas, .jp-OutputArea-output img, .jp-OutputArea-output iframe';

function parseArgs(argv) {
  const args = { timeout: 240, 'open-timeout': 90 };
  for (let i = 2; i < argv.length; i += 2) {
    const key = argv[i].replace(/^--/, '');
    if (!['base', 'token', 'notebook', 'out', 'timeout', 'open-timeout'].includes(key) || i + 1 >= argv.length) {
      throw new Error(`unknown or incomplete argument ${argv[i]}`);
    }
    args[key] = key.endsWith('timeout') ? Number(argv[i + 1]) : argv[i + 1];
  }
  for (const key of ['base', 'token', 'notebook', 'out']) {
    if (!args[key]) throw new Error(`missing --${key}`);
  }
  return args;
}

function log(message) {
  process.stderr.write(`[lab_browser ${new Date().toISOString().slice(11, 19)}] ${message}\n`);
}

// State of the current notebook, read from the JupyterLab application in the page.
function notebookState() {
  const panel = window.jupyterapp.shell.currentWidget;
  if (!panel || !panel.content || !panel.content.widgets || !panel.sessionContext) {
    return { ready: false };
  }
  const kernel = panel.sessionContext.session && panel.sessionContext.session.kernel;
  const cells = panel.content.widgets.map((cell, index) => {
    const model = cell.model;
    const outputs = [];
    if (model.type === 'code') {
      for (let k = 0; k < model.outputs.length; k++) {
        const out = model.outputs.get(k).toJSON();
        outputs.push({
          type: out.output_type,
          name: out.name || null,
          ename: out.ename || null,
          evalue: out.evalue || null,
          mime: out.data ? Object.keys(out.data) : [],
          text: typeof out.text === 'string' ? out.text.slice(0, 2000)
            : Array.isArray(out.text) ? out.text.join('').slice(0, 2000) : null,
        });
      }
    }
    const prompt = cell.node.querySelector('.jp-InputPrompt');
    return {
      index,
      type: model.type,
      source: model.sharedModel.getSource().slice(0, 200),
      executionCount: model.type === 'code' ? model.executionCount : null,
      prompt: prompt ? prompt.textContent.trim() : '',
      outputs,
    };
  });
  return {
    ready: Boolean(kernel) && panel.sessionContext.isReady,
    path: panel.context.path,
    kernelStatus: kernel ? kernel.status : 'none',
    kernelName: kernel ? kernel.name : null,
    cells,
  };
}

// Collect every error the kernel publishes, also those raised in widget callbacks, which
// JupyterLab shows only in its log console and not under any cell.
function watchKernelErrors() {
  window.h8KernelErrors = [];
  window.h8KernelEvents = [];
  const sessionContext = window.jupyterapp.shell.currentWidget.sessionContext;
  sessionContext.statusChanged.connect((_, status) => {
    if (['dead', 'restarting', 'autorestarting', 'unknown'].includes(status)) {
      window.h8KernelEvents.push(status);
    }
  });
  const kernel = sessionContext.session.kernel;
  kernel.iopubMessage.connect((_, msg) => {
    if (msg.header.msg_type === 'error') {
      window.h8KernelErrors.push({
        ename: msg.content.ename,
        evalue: String(msg.content.evalue).slice(0, 1000),
        parent: msg.parent_header && msg.parent_header.msg_type,
        traceback: (msg.content.traceback || []).join('\n').replace(/\u001b\[[0-9;]*m/g, '').slice(-3000),
      });
    }
  });
}

// The text of the dialogs open over JupyterLab (e.g. "Kernel Restarting").
async function openDialogs(page) {
  return page.evaluate(() => [...document.querySelectorAll('.jp-Dialog')]
    .map((d) => d.textContent.replace(/\s+/g, ' ').trim().slice(0, 300)));
}

// The JupyterLab version of the page, once known (named in every failure).
let labVersion = 'unknown (the application did not start)';

// An Error that says which JupyterLab the script was driving and what it waited for.
function labError(what, detail = '') {
  return new Error(`JupyterLab ${labVersion}: ${what}${detail ? `; ${detail}` : ''}`);
}

// Run a JupyterLab command by its id, as the menus and keyboard shortcuts do.
async function runCommand(page, id) {
  const known = await page.evaluate((cmd) => window.jupyterapp.commands.hasCommand(cmd), id);
  if (!known) throw labError(`has no command ${id}`, 'the notebook could not be driven');
  await page.evaluate((cmd) => { window.jupyterapp.commands.execute(cmd); }, id);
}

// Poll the notebook state until `predicate` holds on `stable` polls in a row.
async function waitFor(page, predicate, what, timeoutMs, { pollMs = 250, stable = 1 } = {}) {
  const deadline = Date.now() + timeoutMs;
  let last;
  let streak = 0;
  while (Date.now() < deadline) {
    last = await page.evaluate(notebookState);
    streak = predicate(last) ? streak + 1 : 0;
    if (streak >= stable) return last;
    await page.waitForTimeout(pollMs);
  }
  throw labError(`timed out after ${timeoutMs / 1000} s waiting for ${what}`, 'last state: '
    + JSON.stringify({ kernel: last && last.kernelStatus, prompts: last && last.cells && last.cells.map((c) => c.prompt) }));
}

// "Run All Cells" is over when the kernel is idle, no cell is queued or running, and every
// code cell ran or one of them stopped the run with an error.
function runFinished(state) {
  if (!state.ready || state.kernelStatus !== 'idle') return false;
  const code = state.cells.filter((c) => c.type === 'code');
  if (code.some((c) => c.prompt.startsWith('[*]'))) return false;
  return code.every((c) => c.executionCount !== null)
    || code.some((c) => c.outputs.some((o) => o.type === 'error'));
}

// Tag the viewer elements (big enough to be a picture, not an icon) with an id made of the
// cell index and the element's rank in that cell's outputs. Tags are redone every time: a
// widget may replace its <img> on a change, and the new element gets the old one's id.
async function tagViewers(page) {
  return page.evaluate((selector) => {
    document.querySelectorAll('[data-h8-viewer]').forEach((el) => el.removeAttribute('data-h8-viewer'));
    const cells = window.jupyterapp.shell.currentWidget.content.widgets;
    const found = [];
    cells.forEach((cell, cellIndex) => {
      let rank = 0;
      cell.node.querySelectorAll(selector).forEach((el) => {
        const box = el.getBoundingClientRect();
        if (box.width < 64 || box.height < 64) return;
        el.dataset.h8Viewer = `c${cellIndex}-${rank++}`;
        found.push({
          id: el.dataset.h8Viewer,
          cell: cellIndex,
          tag: el.tagName.toLowerCase(),
          width: Math.round(box.width),
          height: Math.round(box.height),
          src: el.tagName === 'IFRAME' ? (el.getAttribute('src') || '(srcdoc)').slice(0, 200) : null,
        });
      });
    });
    return found;
  }, VIEWER_SELECTOR);
}

// Screenshots of the viewers in the notebook (those of cell `onlyCell` when it is given):
// { viewers, shots: { id: PNG buffer } }.
async function shootViewers(page, onlyCell = null) {
  const viewers = (await tagViewers(page)).filter((v) => onlyCell === null || v.cell === onlyCell);
  const shots = {};
  for (const viewer of viewers) {
    const handle = page.locator(`[data-h8-viewer="${viewer.id}"]`);
    try {
      await handle.scrollIntoViewIfNeeded({ timeout: 5_000 });
      shots[viewer.id] = await handle.screenshot({ animations: 'disabled', timeout: 10_000 });
    } catch (e) {
      // replaced while we looked: the next round sees its successor
    }
  }
  return { viewers: viewers.filter((v) => shots[v.id]), shots };
}

function sameShots(a, b) {
  const ids = Object.keys(a.shots);
  return ids.length === Object.keys(b.shots).length
    && ids.every((id) => b.shots[id] && a.shots[id].equals(b.shots[id]));
}

// Record on each canvas the kind of context the page asked for (webgl2, webgl, 2d), in every
// frame, trame's iframe included. Probing with getContext would create a context on a canvas
// that has none yet and break the page's own drawing, so the page's calls are watched instead.
function recordCanvasContexts() {
  const original = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function getContext(kind, ...rest) {
    const ctx = original.call(this, kind, ...rest);
    if (ctx && !this.dataset.h8Context) this.dataset.h8Context = kind;
    return ctx;
  };
}

// The canvases of every frame with their size and context kind.
async function describeCanvases(page) {
  const result = [];
  for (const frame of page.frames()) {
    let canvases;
    try {
      canvases = await frame.evaluate(() => [...document.querySelectorAll('canvas')].map((c) => {
        const box = c.getBoundingClientRect();
        return { width: Math.round(box.width), height: Math.round(box.height), context: c.dataset.h8Context || 'none' };
      }));
    } catch (e) {
      continue; // a frame that navigated away while we looked
    }
    for (const c of canvases) result.push({ frame: frame.url().slice(0, 120), ...c });
  }
  return result;
}

// Wait until every viewer iframe (trame) has loaded its page and shows a picture element
// (an <img> or <canvas> of at least 64x64 pixels), at most timeoutMs; returns those still
// empty (the test then finds them blank).
async function waitForFrames(page, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  let empty = [];
  do {
    empty = [];
    for (const handle of await page.locator('iframe[data-h8-viewer]').elementHandles()) {
      const frame = await handle.contentFrame();
      let drawn = false;
      if (frame) {
        try {
          drawn = await frame.evaluate(() => document.readyState === 'complete'
            && [...document.querySelectorAll('img, canvas')].some((el) => {
              const box = el.getBoundingClientRect();
              return box.width >= 64 && box.height >= 64;
            }));
        } catch (e) {
          drawn = false; // still navigating
        }
      }
      if (!drawn) empty.push(await handle.getAttribute('data-h8-viewer'));
    }
    if (empty.length === 0) return empty;
    await page.waitForTimeout(500);
  } while (Date.now() < deadline);
  return empty;
}

// Share of the middle (central 60 % each way) of each screenshot that is off its most
// common colour, computed in the page; the same measure the test applies. Used only to wait
// for viewers to draw (a trame viewer shows an empty frame until its first picture comes).
async function drawnShares(page, shots) {
  const encoded = Object.fromEntries(Object.entries(shots).map(([id, buf]) => [id, buf.toString('base64')]));
  return page.evaluate(async (pngs) => {
    const shares = {};
    for (const [id, b64] of Object.entries(pngs)) {
      const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
      const bitmap = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
      const [w, h] = [bitmap.width, bitmap.height];
      const canvas = new OffscreenCanvas(w, h);
      const ctx = canvas.getContext('2d');
      ctx.drawImage(bitmap, 0, 0);
      const [x0, y0] = [Math.floor(0.2 * w), Math.floor(0.2 * h)];
      const data = ctx.getImageData(x0, y0, Math.max(1, Math.floor(0.8 * w) - x0), Math.max(1, Math.floor(0.8 * h) - y0)).data;
      const counts = new Map();
      for (let i = 0; i < data.length; i += 4) {
        const key = (data[i] << 16) | (data[i + 1] << 8) | data[i + 2];
        counts.set(key, (counts.get(key) || 0) + 1);
      }
      let background = 0;
      let most = 0;
      for (const [key, count] of counts) if (count > most) { most = count; background = key; }
      const [r, g, b] = [(background >> 16) & 255, (background >> 8) & 255, background & 255];
      let off = 0;
      for (let i = 0; i < data.length; i += 4) {
        if (Math.max(Math.abs(data[i] - r), Math.abs(data[i + 1] - g), Math.abs(data[i + 2] - b)) > 8) off += 1;
      }
      shares[id] = off / (data.length / 4);
    }
    return shares;
  }, encoded);
}

// Wait until the viewers stop changing (two equal rounds of screenshots) and, with
// `drawn`, until every one of them draws something; at most timeoutMs.
async function settle(page, timeoutMs, onlyCell = null, drawn = false) {
  const deadline = Date.now() + timeoutMs;
  let previous = await shootViewers(page, onlyCell);
  while (Date.now() < deadline) {
    await page.waitForTimeout(700);
    const current = await shootViewers(page, onlyCell);
    if (sameShots(previous, current)) {
      if (!drawn) return current;
      const shares = await drawnShares(page, current.shots);
      if (Object.values(shares).every((share) => share > MIN_DRAWN_SHARE)) return current;
    }
    previous = current;
  }
  return previous;
}

// Wait until the viewers differ from `before` and then hold still, at most timeoutMs.
async function settleAfterChange(page, before, timeoutMs, onlyCell = null) {
  const deadline = Date.now() + timeoutMs;
  let previous = null;
  while (Date.now() < deadline) {
    await page.waitForTimeout(500);
    const current = await shootViewers(page, onlyCell);
    if (!sameShots(before, current) && previous && sameShots(previous, current)) return current;
    previous = current;
  }
  return previous || before;
}

// The ipywidgets controls in output areas: the first slider (a noUiSlider handle) and the
// first dropdown of each cell, which keeps a cell with a whole panel of controls quick.
async function tagControls(page) {
  return page.evaluate(() => {
    const cells = window.jupyterapp.shell.currentWidget.content.widgets;
    const found = [];
    cells.forEach((cell, cellIndex) => {
      const seen = new Set();
      cell.node.querySelectorAll('.jp-OutputArea-output .widget-slider, .jp-OutputArea-output .widget-dropdown').forEach((el) => {
        const kind = el.classList.contains('widget-dropdown') ? 'dropdown' : 'slider';
        if (kind === 'slider' && !el.querySelector('.noUi-handle')) return;
        if (el.classList.contains('mod-disabled') || seen.has(kind)) return;
        seen.add(kind);
        const id = `w${found.length}`;
        el.dataset.h8Control = id;
        const label = el.querySelector('.widget-label');
        const readout = el.querySelector('.widget-readout');
        const select = el.querySelector('select');
        found.push({
          id,
          cell: cellIndex,
          kind,
          label: label ? label.textContent.trim() : '',
          value: kind === 'dropdown' ? (select ? select.value : '') : (readout ? readout.textContent.trim() : ''),
          options: select ? [...select.options].map((o) => o.textContent) : null,
        });
      });
    });
    return found;
  });
}

async function readControl(page, control) {
  const root = page.locator(`[data-h8-control="${control.id}"]`);
  if (control.kind === 'dropdown') {
    return root.locator('select').evaluate((s) => s.options[s.selectedIndex].textContent);
  }
  return root.locator('.widget-readout').evaluate((r) => r.textContent.trim());
}

// Move a slider the way a student does: drag its handle to 70 % of the track.
// Pick another option of a dropdown: the next one (the first after the last).
async function operate(page, control) {
  const root = page.locator(`[data-h8-control="${control.id}"]`);
  await root.scrollIntoViewIfNeeded();
  if (control.kind === 'dropdown') {
    const select = root.locator('select');
    const { count, selected } = await select.evaluate((s) => ({ count: s.options.length, selected: s.selectedIndex }));
    if (count < 2) return false;
    await select.selectOption({ index: (selected + 1) % count });
    return true;
  }
  const track = await root.locator('.noUi-target').boundingBox();
  const handle = await root.locator('.noUi-handle').first().boundingBox();
  if (!track || !handle) return false;
  const y = handle.y + handle.height / 2;
  const vertical = track.height > track.width;
  await page.mouse.move(handle.x + handle.width / 2, y);
  await page.mouse.down();
  if (vertical) {
    await page.mouse.move(handle.x + handle.width / 2, track.y + track.height * 0.3, { steps: 8 });
  } else {
    await page.mouse.move(track.x + track.width * 0.7, y, { steps: 8 });
  }
  await page.mouse.up();
  return true;
}

async function main() {
  const args = parseArgs(process.argv);
  fs.mkdirSync(args.out, { recursive: true });
  const report = {
    notebook: args.notebook,
    jupyterlab: null,
    chromium: null,
    webgl: null,
    timings: {},
    cells: [],
    viewers: [],
    canvases: [],
    interactions: [],
    kernel_errors: [],
    kernel_events: [],
    console_errors: [],
    page_errors: [],
  };
  const t0 = Date.now();
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'autoconnect-chromium-'));
  let context;
  let page;
  try {
    context = await chromium.launchPersistentContext(userDataDir, {
      executablePath: CHROMIUM,
      headless: true,
      args: CHROMIUM_ARGS,
      viewport: VIEWPORT,
    });
    report.chromium = context.browser() ? context.browser().version() : null;
    await context.addInitScript(recordCanvasContexts);
    page = context.pages()[0] || await context.newPage();
    page.on('console', (msg) => {
      if (msg.type() === 'error') report.console_errors.push(msg.text().slice(0, 500));
    });
    page.on('pageerror', (err) => report.page_errors.push(String(err).slice(0, 500)));

    report.webgl = await page.evaluate(() => {
      const gl = document.createElement('canvas').getContext('webgl2');
      if (!gl) return null;
      const info = gl.getExtension('WEBGL_debug_renderer_info');
      return gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER);
    });

    const url = `${args.base}/lab/tree/${encodeURI(args.notebook)}?reset&token=${args.token}`;
    log(`open ${args.base}/lab/tree/${args.notebook}`);
    await page.goto(url, { waitUntil: 'domcontentloaded', timeout: 60_000 });
    await page.waitForFunction(() => window.jupyterapp && window.jupyterapp.shell, null, { timeout: 60_000 })
      .catch(() => { throw labError('timed out after 60 s waiting for window.jupyterapp (is expose_app_in_browser on?)'); });
    labVersion = await page.evaluate(() => window.jupyterapp.version);
    report.jupyterlab = labVersion;
    log(`JupyterLab ${labVersion}`);
    await page.evaluate(() => window.jupyterapp.restored);
    await waitFor(page, (s) => s.ready && s.path && s.kernelStatus === 'idle', 'the notebook and its kernel', args['open-timeout'] * 1000, { stable: 2 });
    report.timings.open_s = (Date.now() - t0) / 1000;
    await page.evaluate(watchKernelErrors);

    // Run all cells: the command behind the Run menu's "Run All Cells".
    const t1 = Date.now();
    await runCommand(page, 'notebook:run-all-cells');
    await page.waitForTimeout(500);
    const state = await waitFor(page, runFinished, 'all cells to run', args.timeout * 1000, { pollMs: 500, stable: 2 });
    report.timings.run_all_s = (Date.now() - t1) / 1000;
    report.kernel = state.kernelName;
    report.cells = state.cells.filter((c) => c.type === 'code');
    report.dialogs_after_run = await openDialogs(page);
    log(`ran ${report.cells.length} code cells in ${report.timings.run_all_s} s`);

    // Viewers: let them draw (a trame iframe loads its page and streams the scene).
    const t2 = Date.now();
    await page.waitForTimeout(1000);
    await tagViewers(page);
    report.frames_not_loaded = await waitForFrames(page, 30_000);
    const first = await settle(page, 30_000, null, true);
    for (const v of first.viewers) {
      const file = `viewer_${v.id}.png`;
      fs.writeFileSync(path.join(args.out, file), first.shots[v.id]);
      report.viewers.push({ ...v, screenshot: file });
    }
    report.canvases = await describeCanvases(page);
    await page.screenshot({ path: path.join(args.out, 'notebook_top.png') });
    report.timings.viewers_s = (Date.now() - t2) / 1000;
    log(`${first.viewers.length} viewers, ${report.canvases.length} canvases`);

    // Turn the first interactive (iframe) viewer with the mouse, as a student does.
    const turnable = first.viewers.find((v) => v.tag === 'iframe');
    if (turnable) {
      const before = await settle(page, 5_000, turnable.cell);
      const box = await page.locator(`[data-h8-viewer="${turnable.id}"]`).boundingBox();
      const [x, y] = [box.x + box.width / 2, box.y + box.height / 2];
      await page.mouse.move(x, y);
      await page.mouse.down();
      await page.mouse.move(x + box.width / 4, y + box.height / 10, { steps: 10 });
      await page.mouse.up();
      const after = await settleAfterChange(page, before, 20_000, turnable.cell);
      report.rotation = { id: turnable.id, cell: turnable.cell, before: null, after: null };
      for (const [side, shots] of [['before', before.shots], ['after', after.shots]]) {
        if (!shots[turnable.id]) continue;
        report.rotation[side] = `rotate_${side}_${turnable.id}.png`;
        fs.writeFileSync(path.join(args.out, report.rotation[side]), shots[turnable.id]);
      }
      log(`turned viewer ${turnable.id} with the mouse`);
    }

    // Widgets: operate each slider and dropdown; screenshot before and after the viewers of
    // the control's own cell, or every viewer when that cell has none.
    const t3 = Date.now();
    const controls = await tagControls(page);
    for (const control of controls) {
      const watched = first.viewers.some((v) => v.cell === control.cell) ? control.cell : null;
      const before = await settle(page, 5_000, watched);
      const beforeValue = await readControl(page, control);
      const operated = await operate(page, control);
      await waitFor(page, (s) => s.kernelStatus === 'idle', 'the kernel after the widget change', 60_000, { stable: 2 });
      const after = operated ? await settleAfterChange(page, before, 20_000, watched) : before;
      const afterValue = await readControl(page, control);
      const entry = {
        ...control,
        operated,
        value_before: beforeValue,
        value_after: afterValue,
        dialogs: await openDialogs(page),
        kernel_events: await page.evaluate(() => window.h8KernelEvents.slice()),
        viewers: [],
      };
      const ids = [...new Set([...Object.keys(before.shots), ...Object.keys(after.shots)])].sort();
      for (const id of ids) {
        const item = { id, cell: Number(id.slice(1).split('-')[0]), before: null, after: null };
        for (const [side, shots] of [['before', before.shots], ['after', after.shots]]) {
          if (!shots[id]) continue;
          item[side] = `${control.id}_${side}_${id}.png`;
          fs.writeFileSync(path.join(args.out, item[side]), shots[id]);
        }
        item.identical_png = Boolean(before.shots[id] && after.shots[id] && before.shots[id].equals(after.shots[id]));
        entry.viewers.push(item);
      }
      report.interactions.push(entry);
      log(`${control.kind} "${control.label}" in cell ${control.cell}: ${beforeValue} -> ${afterValue}`);
    }
    report.timings.widgets_s = (Date.now() - t3) / 1000;
    const finalState = await page.evaluate(notebookState);
    report.cells_after_widgets = finalState.cells.filter((c) => c.type === 'code');
    report.kernel_errors = await page.evaluate(() => window.h8KernelErrors);
    report.kernel_events = await page.evaluate(() => window.h8KernelEvents);
    await page.screenshot({ path: path.join(args.out, 'notebook_end.png') });
  } catch (err) {
    report.failure = String(err && err.stack ? err.stack : err).slice(0, 4000);
    if (!report.failure.includes('JupyterLab ')) {
      report.failure = `JupyterLab ${labVersion}: ${report.failure}`;
    }
    log(`failure: ${report.failure.split('\n')[0]}`);
    if (page) {
      report.dialogs_at_failure = await openDialogs(page).catch(() => []);
      report.failure_screenshot = await page.screenshot({ path: path.join(args.out, 'failure.png'), fullPage: true })
        .then(() => 'failure.png', () => null);
      // what the kernel said before the run broke off, when the page still answers
      const said = await page.evaluate(() => [window.h8KernelErrors || [], window.h8KernelEvents || []])
        .catch(() => [[], []]);
      [report.kernel_errors, report.kernel_events] = said;
    }
  } finally {
    if (context) await context.close().catch(() => {});
    fs.rmSync(userDataDir, { recursive: true, force: true });
    report.timings.total_s = (Date.now() - t0) / 1000;
    fs.writeFileSync(path.join(args.out, 'report.json'), JSON.stringify(report, null, 2));
  }
  return 0;
}

main().then((code) => process.exit(code), (err) => {
  log(String(err && err.stack ? err.stack : err));
  process.exit(1);
});
