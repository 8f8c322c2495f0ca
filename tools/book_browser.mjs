// Read pages of the rendered course (make book) in headless Debian chromium.
//
// Usage:
//   node tools/book_browser.mjs --site _build/html --page 00_tour.html --out DIR
//
// Opens the site's index.html from disk (file://, no server: the site is static), records
// the lessons its table of contents links to, in order, then opens the page and records,
// for every code cell, its source and its output pictures: each <img> with the size it was
// decoded at (0 when it did not load) and a PNG screenshot of it. Also records the page's
// console errors and failed requests to files of the site (a missing image or stylesheet),
// and how many formulas MathJax typeset.
// It writes DIR/report.json (read by tests/browser/test_book.py, which judges the pixels) and
// the screenshots next to it. Exit status: 0 when the report was written, 1 otherwise.
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-background-networking',
  '--disable-component-update', '--no-first-run', '--disable-dev-shm-usage'];

function parseArgs(argv) {
  const args = {};
  for (let i = 2; i < argv.length; i += 2) {
    const key = argv[i].replace(/^--/, '');
    if (!['site', 'page', 'out'].includes(key) || i + 1 >= argv.length) {
      throw new Error(`unknown or incomplete argument ${argv[i]}`);
    }
    args[key] = argv[i + 1];
  }
  for (const key of ['site', 'page', 'out']) {
    if (!args[key]) throw new Error(`--${key} is required`);
  }
  return args;
}

async function main() {
  const args = parseArgs(process.argv);
  const site = path.resolve(args.site);
  fs.mkdirSync(args.out, { recursive: true });
  const report = { console_errors: [], failed_files: [], cells: [] };
  const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
  try {
    report.chromium = browser.version();
    const page = await browser.newPage({ viewport: { width: 1280, height: 1000 } });
    page.on('console', (msg) => {
      if (msg.type() === 'error') report.console_errors.push(msg.text().slice(0, 300));
    });
    page.on('requestfailed', (req) => {
      if (req.url().startsWith('file:')) report.failed_files.push(req.url());
    });

    await page.goto(pathToFileURL(path.join(site, 'index.html')).href, { waitUntil: 'load' });
    report.index_title = await page.title();
    report.toc = await page.$$eval('.bd-main .toctree-wrapper a.reference.internal',
      (links) => links.map((a) => ({ href: a.getAttribute('href'), text: a.textContent.trim() })));

    await page.goto(pathToFileURL(path.join(site, args.page)).href, { waitUntil: 'load' });
    report.title = await page.title();
    // formulas: MathJax (served by the site itself) typesets every $...$ of the page
    await page.waitForFunction(() => window.MathJax && window.MathJax.startup
      && window.MathJax.startup.promise, null, { timeout: 20_000 }).catch(() => null);
    await page.evaluate(() => (window.MathJax && window.MathJax.startup
      ? window.MathJax.startup.promise : null)).catch(() => null);
    report.math = await page.evaluate(() => ({
      formulas: document.querySelectorAll('.bd-article .math').length,
      typeset: document.querySelectorAll('.bd-article .math mjx-container').length,
      mathjax: window.MathJax && window.MathJax.version ? window.MathJax.version : null,
    }));
    const cells = await page.$$('div.cell');
    for (let i = 0; i < cells.length; i += 1) {
      const cell = cells[i];
      const source = await cell.$eval('.cell_input', (el) => el.textContent).catch(() => '');
      const entry = { index: i, source: source.slice(0, 2000), images: [], text: '' };
      entry.text = await cell.$eval('.cell_output', (el) => el.textContent).catch(() => '');
      const images = await cell.$$('.cell_output img');
      for (let k = 0; k < images.length; k += 1) {
        const img = images[k];
        await img.scrollIntoViewIfNeeded();
        const size = await img.evaluate((el) => ({
          src: el.getAttribute('src'), width: el.naturalWidth, height: el.naturalHeight,
          complete: el.complete,
        }));
        const shot = `cell${i}_img${k}.png`;
        if (size.width > 0) await img.screenshot({ path: path.join(args.out, shot) });
        entry.images.push({ ...size, screenshot: size.width > 0 ? shot : null });
      }
      report.cells.push(entry);
    }
  } finally {
    await browser.close();
  }
  fs.writeFileSync(path.join(args.out, 'report.json'), JSON.stringify(report, null, 1));
}

main().catch((err) => {
  console.error(String(err && err.stack ? err.stack : err));
  process.exit(1);
});
