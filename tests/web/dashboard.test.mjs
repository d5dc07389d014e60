// The operator dashboard in a real browser (issue 7): Debian's chromium,
// driven by playwright-core, against a real sightline-server fed by a short
// simulated mission (sightline-sim run over DDS on loopback). Checks that
// agents and frontiers reach the 3D scene and the table, that a goto sent
// from a frontier's row is acknowledged by the agent, that an explore-sync
// from an agent's card reaches the agent and runs its cycle, that frontiers
// a teammate has seen are marked and filtered, and that the page
// reconnects by itself when its WebSocket drops, both from the client side
// and when the server restarts. Screenshots of the main views are saved to
// $SIGHTLINE_ARTIFACTS.
//
// Run by ctest (tests/CMakeLists.txt) with the binaries in the environment:
//   SIGHTLINE_SERVER_BIN, SIGHTLINE_SIM_BIN, SIGHTLINE_WEB_ROOT, SIGHTLINE_ARTIFACTS

import assert from 'node:assert/strict';
import { existsSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join } from 'node:path';
import { after, before, test } from 'node:test';

import { Mission, launchChromium, waitFor } from './mission.mjs';

const env = (name) => {
  const v = process.env[name];
  if (!v) throw new Error(`${name} is not set (run this through ctest)`);
  return v;
};
if (Number(process.versions.node.split('.')[0]) < 20) {
  throw new Error(`Node.js ${process.versions.node}: playwright-core needs 20 or newer`);
}
const webRoot = env('SIGHTLINE_WEB_ROOT');
const artifacts = env('SIGHTLINE_ARTIFACTS');
const chromiumPath = process.env.SIGHTLINE_CHROMIUM || '/usr/bin/chromium';
if (!existsSync(chromiumPath)) {
  throw new Error(`no browser at ${chromiumPath}: run deploy/install-deps.sh (Debian's chromium)`);
}
// playwright-core as web/ installed it (npm ci, deploy/install-deps.sh).
const { chromium } = createRequire(join(webRoot, 'package.json'))('playwright-core');

const mission = new Mission({
  serverBin: env('SIGHTLINE_SERVER_BIN'),
  simBin: env('SIGHTLINE_SIM_BIN'),
  webRoot,
  world: 'office',
  agents: 'ugv:2,uav:1',
  duration: 900,
  realtime: 2,
  artifacts,
});
let browser;
let page;
const pageErrors = [];

// What the page reports for tests (web/src/main.js).
const state = () => page.evaluate(() => ({ ...window.sightline.state }));

before(async () => {
  await mission.startServer();
  mission.startSim();
  browser = await launchChromium(chromium);
  page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => {
    // HTTP errors the page handles (a 404 route preview, a 409 command) are
    // logged by chromium as "Failed to load resource"; they are not errors
    // of the page.
    if (m.type() === 'error' && !m.text().startsWith('Failed to load resource')) {
      pageErrors.push(`console: ${m.text()}`);
    }
  });
  await page.goto(`${mission.url}/#token=${mission.token}`);
});

after(async () => {
  if (browser) await browser.close();
  await mission.close();
});

test('agents and frontiers appear in the scene and in the table', async () => {
  await page.waitForFunction(
    () => {
      const s = window.sightline?.state;
      return s && s.connected && s.agents >= 3 && s.frontiersInScene > 0 && s.frontierRows > 0;
    },
    null,
    { timeout: 120000 },
  );
  const s = await state();
  assert.equal(s.webgl, true, 'WebGL (SwiftShader) renders the scene');
  assert.equal(s.frontiersInScene, s.frontiers, 'one instance per frontier of the stream');
  // The token left the address bar once read.
  assert.ok(!page.url().includes('token='), `the token stays in the address bar: ${page.url()}`);
  for (const id of [1, 2, 3]) {
    const card = page.getByTestId(`agent-card-${id}`);
    await card.waitFor();
    assert.match(await card.getAttribute('data-link'), /^(up|down|unreachable)$/);
  }
  // The UAV explores on board; its mode is what its status says.
  assert.match(await page.getByTestId('agent-card-3').getAttribute('data-mode'), /^(explore|idle)$/);
  // The table's rows as the page counts them (read together: it refreshes).
  const rows = await page.evaluate(() => ({
    dom: document.querySelectorAll('[data-testid^=frontier-row-]').length,
    state: window.sightline.state.frontierRows,
  }));
  assert.equal(rows.dom, rows.state);
  // The simulator's ground truth reaches the plot.
  await page.waitForFunction(() => window.sightline.state.coverageSamples >= 2, null, {
    timeout: 60000,
  });
  await page.getByTestId('coverage-panel').waitFor({ state: 'visible' });
  await page.screenshot({ path: join(artifacts, 'dashboard.png') });
  assert.deepEqual(pageErrors, []);
});

test('frontiers a teammate has seen are marked pruned and filtered by state', async () => {
  // Three robots in one office: a teammate's stored viewpoint soon covers
  // someone's frontier (the server's pruned_by).
  await waitFor('a pruned frontier on the server', async () =>
    (await mission.api('/api/v1/frontiers?state=pruned&limit=1')).total > 0, 120000);
  const filter = page.getByTestId('frontier-filter-state');
  try {
    await filter.selectOption('pruned');
    const rows = () => page.evaluate(() => [...document.querySelectorAll('[data-testid^=frontier-row-]')]
      .map((tr) => ({ pruned: tr.dataset.pruned, seenBy: tr.children[7].textContent })));
    // Frontiers come and go: wait for a listing in which every row is pruned
    // and names the viewpoint that saw it.
    await waitFor('only pruned rows, each naming its viewpoint', async () => {
      const r = await rows();
      return r.length > 0 && r.every((x) => x.pruned === 'true' && /viewpoint \d+/.test(x.seenBy));
    }, 30000);
    await page.screenshot({ path: join(artifacts, 'dashboard-pruned.png') });
    await filter.selectOption('open');
    await waitFor('only open rows', async () => {
      const r = await rows();
      return r.length > 0 && r.every((x) => x.pruned === 'false' && x.seenBy === '—');
    }, 30000);
  } finally {
    await filter.selectOption('');  // the later tests read every row
  }
  assert.deepEqual(pageErrors, []);
});

test('goto on a frontier asks first, names the robot, and the agent acknowledges', async () => {
  // Select UGV 1 by its name on the card (the card's buttons send commands).
  await page.getByTestId('agent-card-1').locator('.agent-name').click();
  await waitFor('the selected agent', async () => (await state()).selectedAgent === 1);
  // UGV 1 takes one of its own frontiers (a goto-frontier on the wire). A
  // frontier can vanish between the click and the agent's answer (it was
  // explored meanwhile): then the agent rejects it or the server refuses
  // it, and the next one is tried.
  for (let attempt = 1; ; ++attempt) {
    const first = page.locator('[data-testid^=frontier-goto-1-]').first();
    await first.waitFor();
    const frontier = (await first.getAttribute('data-testid')).replace('frontier-goto-', '');
    // Click that frontier's own button: the table refreshes meanwhile, so
    // `first` may be another row by the time of the click. If the row went
    // (the frontier was explored), try the next one.
    try {
      await page.getByTestId(`frontier-goto-${frontier}`).click({ timeout: 3000 });
    } catch (e) {
      assert.ok(attempt < 5, `frontier rows kept vanishing before the click: ${e}`);
      continue;
    }
    const dialog = page.getByTestId('confirm-dialog');
    await dialog.waitFor({ state: 'visible' });
    const message = await page.getByTestId('confirm-message').textContent();
    assert.match(message, /UGV 1/, message);
    assert.match(message, new RegExp(frontier.replace('-', '/')), message);
    if (attempt === 1) await page.screenshot({ path: join(artifacts, 'dashboard-goto-confirm.png') });
    const before = await mission.api('/api/v1/commands?limit=100');
    await page.getByTestId('confirm-ok').click();
    await dialog.waitFor({ state: 'hidden' });

    // The new command as the server has it, if the server took it.
    const command = await waitFor('the goto command on the server', async () => {
      const list = await mission.api('/api/v1/commands?limit=100');
      const c = list.items.find(
        (x) => x.agent === 1 && !before.items.some((b) => b.id === x.id) && x.kind === 'goto_frontier',
      );
      if (c) return c;
      const refused = await page.locator('[data-testid^=command-local-][data-state=error]').count();
      return refused > 0 ? { refused: true } : null;
    });
    let final = null;
    if (!command.refused) {
      // Acknowledged by the agent, on the server and on the page.
      final = await waitFor('the agent to acknowledge the goto', async () => {
        const c = await mission.api(`/api/v1/commands/${command.id}`);
        return ['accepted', 'completed', 'rejected'].includes(c.state) ? c.state : null;
      }, 60000);
      const entry = page.getByTestId(`command-${command.id}`);
      await waitFor('the page to show the acknowledgement', async () =>
        (await entry.getAttribute('data-state')) === final ||
        (final === 'accepted' && (await entry.getAttribute('data-state')) === 'completed'), 30000);
    }
    if (final === 'accepted' || final === 'completed') break;
    assert.ok(attempt < 5, `five frontiers in a row were gone before UGV 1 took them`);
  }
  assert.deepEqual(pageErrors, []);
});

test('explore-sync with a duration goes from the card to the agent', async () => {
  // UAV 3: explore 20 s, then return to sync, then resume.
  const duration = page.getByTestId('agent-sync-duration-3');
  await duration.fill('20');
  const before = await mission.api('/api/v1/commands?limit=100');
  await page.getByTestId('agent-sync-3').click();
  const command = await waitFor('the explore-sync on the server', async () => {
    const list = await mission.api('/api/v1/commands?limit=100');
    return list.items.find(
      (c) => c.agent === 3 && c.kind === 'explore_sync' && !before.items.some((b) => b.id === c.id),
    );
  });
  assert.equal(command.params.duration_s, 20);
  await waitFor('the agent to accept it', async () => {
    const c = await mission.api(`/api/v1/commands/${command.id}`);
    return c.state === 'accepted';
  }, 60000);
  // Its status says so, on the server and on its card.
  await waitFor('the UAV in explore-sync', async () => {
    const a = await mission.api('/api/v1/agents/3');
    return a.mode === 'explore_sync';
  }, 30000);
  await waitFor('the card in explore-sync', async () =>
    (await page.getByTestId('agent-card-3').getAttribute('data-mode')) === 'explore_sync', 30000);
  await waitFor('the page to show the command accepted', async () =>
    (await page.getByTestId(`command-${command.id}`).getAttribute('data-state')) === 'accepted', 30000);
  // The cycle as the server records it in the event log (phases can be
  // brief; the log keeps them all): after 20 s of mission time the UAV
  // turns back to sync (returning until its link is up, then syncing for
  // its dwell), then goes back to exploring. Checked in the plain build
  // only: under the sanitizers the simulator runs far below its 2x and the
  // cycle did not complete within 200 s of wall time (the release pass of
  // the same CI run checks it).
  if (process.env.SIGHTLINE_SANITIZED) {
    assert.deepEqual(pageErrors, []);
    return;
  }
  const syncEvents = async () => {
    const out = [];
    for (let after = 0; ;) {
      const page = await mission.api(`/api/v1/events?after=${after}&limit=1000`);
      for (const e of page.items) {
        if (e.source === 'agent/3' && e.message.startsWith('explore-sync: ')) out.push(e.message);
      }
      if (page.next_cursor === null || !page.items.length) return out;
      after = page.next_cursor;
    }
  };
  await waitFor('the UAV to turn back to sync and explore again', async () => {
    const phases = await syncEvents();
    const turned = phases.findIndex((m) => /returning|syncing/.test(m));
    return turned >= 0 && phases.slice(turned + 1).includes('explore-sync: exploring');
  }, 120000, 500);
  assert.deepEqual(pageErrors, []);
});

test('a dropped WebSocket reconnects by itself', async () => {
  // From the client side, as a network drop would.
  const first = await state();
  await page.evaluate(() => window.sightline.dropStream());
  await waitFor('a reconnect after the drop', async () => {
    const s = await state();
    return s.connected && s.reconnects > first.reconnects && s.lastSnapshotAt > first.lastSnapshotAt;
  });

  // The server goes away and comes back on the same port and mission.
  const port = mission.port;
  await mission.stopServer();
  await waitFor('the page to notice', async () => !(await state()).connected);
  const down = await state();
  assert.notEqual(down.streamState, 'unauthorized');
  await page.screenshot({ path: join(artifacts, 'dashboard-reconnecting.png') });
  await mission.startServer(port);
  await waitFor('the page to reconnect to the restarted server', async () => {
    const s = await state();
    // A new snapshot (which replaces the page's state) with the team in it.
    return s.connected && s.reconnects > down.reconnects && s.lastSnapshotAt > down.lastSnapshotAt &&
      s.agents >= 3 && s.frontiersInScene > 0;
  }, 60000);
});
