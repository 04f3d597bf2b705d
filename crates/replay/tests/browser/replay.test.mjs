// Drives a replay page written by `cargo xtask test --suite browser` in headless Chromium
// (Debian's, through playwright-core) and checks what it draws against the record it was
// made from. Inputs come from the environment:
//   REPLAY_HTML  the page          REPLAY_JSON  its record (docs/replay-schema.md)
//   SCREENSHOT   where to save a PNG of the page
//   CHROMIUM     the browser (default /usr/bin/chromium)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const need = name => {
  const value = process.env[name];
  if (!value) throw new Error(`set ${name} (cargo xtask test --suite browser does)`);
  return value;
};
const record = JSON.parse(readFileSync(need('REPLAY_JSON'), 'utf8'));
const pageUrl = pathToFileURL(need('REPLAY_HTML')).href;
const longest = Math.max(...record.tracks.map(t => t.steps.length));

let browser;
let page;
const problems = [];
const requests = [];

// What the record says each board shows after global step k: a track that has
// ended holds its last frame.
function expected(track, k) {
  const f = Math.min(k, track.steps.length);
  const frame = f === 0 ? track.start : track.steps[f - 1].after;
  const active = track.start.flies.map(() => true);
  let caught = 0;
  for (const step of track.steps.slice(0, f)) {
    step.captured_by.forEach((by, j) => {
      if (by !== null) { active[j] = false; caught += 1; }
    });
  }
  const played = f === 0 ? null : track.steps[f - 1];
  const blocked = played ? played.events.filter(e => e.startsWith('blocked')).length : 0;
  const flashes = played ? played.captured_by.filter(by => by !== null).length : 0;
  return { step: f, spiders: frame.spiders, flies: frame.flies, active, caught, blocked, flashes };
}

// What the page draws: read back from the SVG's data attributes.
function drawn() {
  return page.$$eval('section.board', boards => boards.map(board => {
    const cells = selector => [...board.querySelectorAll(selector)]
      .sort((a, b) => Number(a.dataset.id) - Number(b.dataset.id))
      .map(g => [Number(g.dataset.x), Number(g.dataset.y)]);
    return {
      method: board.dataset.method,
      step: Number(board.querySelector('.stepcount').dataset.step),
      stepText: board.querySelector('.stepcount').textContent,
      caught: Number(board.querySelector('.captures').dataset.captures),
      blocked: board.querySelectorAll('g.marks line.blocked-by-edge, g.marks line.blocked-by-spider').length,
      flashes: board.querySelectorAll('g.marks circle.flash').length,
      spiders: cells('g.spider'),
      flies: cells('g.fly'),
      active: [...board.querySelectorAll('g.fly')]
        .sort((a, b) => Number(a.dataset.id) - Number(b.dataset.id))
        .map(g => g.dataset.active === 'true'),
    };
  }));
}

async function check(k) {
  const boards = await drawn();
  assert.equal(boards.length, record.tracks.length);
  record.tracks.forEach((track, t) => {
    const want = expected(track, k);
    const got = boards[t];
    const where = `${track.method} at step ${k}`;
    assert.equal(got.method, track.method);
    assert.equal(got.step, want.step, `${where}: step counter`);
    assert.equal(got.stepText, `step ${want.step} / ${track.steps.length}`, `${where}: step text`);
    assert.deepEqual(got.spiders, want.spiders, `${where}: spiders`);
    assert.deepEqual(got.flies, want.flies, `${where}: flies`);
    assert.deepEqual(got.active, want.active, `${where}: free flies`);
    assert.equal(got.caught, want.caught, `${where}: captures`);
    assert.equal(got.blocked, want.blocked, `${where}: blocked moves marked`);
    assert.equal(got.flashes, want.flashes, `${where}: capture flashes`);
  });
  assert.equal(Number(await page.getAttribute('#clock', 'data-step')), k, 'global clock');
  assert.equal(Number(await page.inputValue('#scrub')), k, 'scrub slider');
}

before(async () => {
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    // CI runs as root, where Chromium's sandbox cannot start.
    args: ['--no-sandbox'],
  });
  // Offline, and every request recorded: the page must need nothing but itself.
  const context = await browser.newContext({ offline: true, viewport: { width: 1280, height: 800 } });
  page = await context.newPage();
  page.on('console', message => {
    if (message.type() === 'error' || message.type() === 'warning') problems.push(message.text());
  });
  page.on('pageerror', error => problems.push(error.message));
  page.on('request', request => requests.push(request.url()));
  await page.goto(pageUrl);
});

after(async () => {
  if (browser) await browser.close();
});

test('the record has several methods and enough steps to step through', () => {
  assert.ok(record.tracks.length >= 2, 'side by side needs two tracks');
  assert.ok(longest >= 6, `longest track has ${longest} steps`);
  assert.equal(record.schema_version, 1);
});

test('step 0 draws every piece at the record\'s start cells', async () => {
  await check(0);
});

test('"next" k times, then → and ←, draw the record\'s steps', async () => {
  const k = 5;
  for (let i = 0; i < k; i++) await page.click('#next');
  await check(k);
  await page.keyboard.press('ArrowRight');
  await check(k + 1);
  await page.keyboard.press('ArrowLeft');
  await page.keyboard.press('ArrowLeft');
  await check(k - 1);
  await page.click('#prev');
  await check(k - 2);
});

test('the last step shows every track\'s full length and captures', async () => {
  await page.keyboard.press('End');
  await check(longest);
  const boards = await drawn();
  record.tracks.forEach((track, t) => {
    assert.equal(boards[t].step, track.length);
    assert.equal(boards[t].caught, track.captured);
  });
  // Past the end of a shorter track, its board says it has finished.
  const finished = await page.$$eval('section.board.done', b => b.length);
  assert.equal(finished, record.tracks.length);
});

test('the slider and space play the episode', async () => {
  await page.$eval('#scrub', slider => {
    slider.value = '2';
    slider.dispatchEvent(new Event('input', { bubbles: true }));
  });
  await check(2);
  await page.keyboard.press('Home');
  await check(0);
  await page.selectOption('#speed', '32');
  await page.keyboard.press(' ');
  await page.waitForFunction(() => Number(document.getElementById('clock').dataset.step) >= 3);
  await page.keyboard.press(' ');
  const stopped = Number(await page.getAttribute('#clock', 'data-step'));
  await page.waitForTimeout(200);
  assert.equal(Number(await page.getAttribute('#clock', 'data-step')), stopped, 'space paused');
  await check(stopped);
});

test('a screenshot of a mid-episode step', async () => {
  await page.keyboard.press('Home');
  const k = Math.min(6, longest);
  for (let i = 0; i < k; i++) await page.keyboard.press('ArrowRight');
  await check(k);
  await page.screenshot({ path: need('SCREENSHOT'), fullPage: true });
});

test('no console errors and no request but the page itself', () => {
  assert.deepEqual(problems, []);
  assert.deepEqual([...new Set(requests)], [pageUrl]);
});
