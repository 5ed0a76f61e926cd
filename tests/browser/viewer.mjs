// Drives the web app in Debian's headless Chromium: upload, wait for the rig, pick bones, play a motion, download.
// node viewer.mjs URL SAMPLE OUTDIR LYING DISC -> prints one JSON line of what it saw; writes OUTDIR/screenshot.png, download.glb
// (LYING: the sample on its back, uploaded once as it comes and once with "it stands upright" ticked; DISC: the sample
// on a disc, uploaded last)
import { createRequire } from 'node:module';

const { chromium } = createRequire(`${process.env.NODE_PATH}/`)('playwright-core');  // ESM ignores NODE_PATH

const [url, sample, outdir, lying, disc] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const page = await browser.newPage({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
const errors = [];
page.on('pageerror', (e) => errors.push(String(e)));
const seen = {};
try {
  await page.goto(url);
  await page.waitForFunction(() => window.appState && window.appState.ready, null, { timeout: 30000 });
  await page.setInputFiles('#file', sample);
  await page.click('#rig');
  await page.waitForFunction(() => ['done', 'failed'].includes(window.appState.status) && (window.appState.bones > 0 || window.appState.status === 'failed'),
                             null, { timeout: 180000 });
  seen.status = await page.evaluate(() => window.appState.status);
  seen.bones = await page.evaluate(() => window.appState.bones);
  seen.stages = await page.$$eval('#stages li', (li) => li.map((x) => x.textContent));
  seen.pose = await page.evaluate(() => window.appState.pose);
  await page.selectOption('#pose', 'input');
  seen.poseToggled = await page.evaluate(() => window.appState.pose);
  await page.selectOption('#pose', 'rest');
  await page.selectOption('#bone', { label: 'LeftArm' });
  seen.heatLeftArm = await page.evaluate(() => window.appState.heatSum);
  await page.selectOption('#bone', { label: 'RightUpLeg' });
  seen.heatRightUpLeg = await page.evaluate(() => window.appState.heatSum);
  await page.screenshot({ path: `${outdir}/screenshot.png` });
  await page.selectOption('#motion', 'walk');
  await page.waitForFunction(() => window.appState.clip !== null, null, { timeout: 60000 });
  seen.clip = await page.evaluate(() => window.appState.clip);
  await page.click('#play');
  // The clip loops, so count the polls at which its time moved rather than one difference that may wrap.
  let last = await page.evaluate(() => window.appState.time);
  seen.timeMoves = 0;
  for (let i = 0; i < 10; i++) {
    await page.waitForTimeout(150);
    const now = await page.evaluate(() => window.appState.time);
    if (now !== last) seen.timeMoves += 1;
    last = now;
  }
  seen.frames = await page.evaluate(() => window.appState.frames);
  await page.screenshot({ path: `${outdir}/screenshot_walk.png` });
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#downloads a')]);
  await download.saveAs(`${outdir}/download.glb`);
  seen.downloaded = download.suggestedFilename();
  seen.notes = await page.$$eval('#warnings li', (li) => li.map((x) => x.textContent));
  for (const [key, upright] of [['lyingNotes', false], ['uprightNotes', true]]) {
    await page.evaluate(() => { window.appState.status = 'uploading'; });
    await page.setInputFiles('#file', lying);
    await page.setChecked('input[name=upright]', upright);
    await page.click('#rig');
    await page.waitForFunction(() => ['done', 'failed'].includes(window.appState.status), null, { timeout: 180000 });
    seen[key] = await page.$$eval('#warnings li', (li) => li.map((x) => x.textContent));
  }
  await page.evaluate(() => { window.appState.status = 'uploading'; window.appState.bones = 0; });
  await page.setInputFiles('#file', disc);
  await page.setChecked('input[name=upright]', false);
  await page.click('#rig');
  await page.waitForFunction(() => ['done', 'failed'].includes(window.appState.status) && (window.appState.bones > 0 || window.appState.status === 'failed'),
                             null, { timeout: 180000 });
  seen.discNotes = await page.$$eval('#warnings li', (li) => li.map((x) => x.textContent));
  // the previous character's skeleton may still be counted for a moment while the new one loads
  await page.waitForFunction(() => window.appState.bones === 53, null, { timeout: 30000 }).catch(() => {});
  seen.discBones = await page.evaluate(() => window.appState.bones);
} finally {
  seen.errors = errors;
  console.log(JSON.stringify(seen));
  await browser.close();
}
