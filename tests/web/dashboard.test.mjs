// The operator dashboard in a real browser (issue 7): Debian's chromium,
// driven by playwright-core, against a real sightline-server fed by a short
// simulated mission (sightline-sim run over DDS on loopback). Checks that
// agents and frontiers reach the 3D scene and the table, that the agents'
// mission areas are drawn as boxes and shown on their cards, that a goto
// sent from a frontier's row is acknowledged by the agent, that a goto to a
// point clicked in the 3D view is previewed, confirmed and acknowledged
// (and completed, in the plain build), that an explore-sync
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
// As the page prints a point (util.js fmtPoint: no "-0.0").
const fmtPoint = (p) => `(${p.map((c) => c.toFixed(1).replace(/^-(0\.0)$/, '$1')).join(', ')})`;
const near = (p, q, m) => Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]) <= m;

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

test('mission areas are drawn as boxes, one per distinct area, and shown on the cards', async () => {
  // sightline-sim gives every agent the world's explorable box as its
  // mission area (tools/sightline_sim/explore.cpp): one box, shared by all.
  const agents = await waitFor('every agent to report its mission area', async () => {
    const { items } = await mission.api('/api/v1/agents');
    return items.length >= 3 && items.every((a) => a.mission_area) ? items : null;
  }, 60000);
  const expected = new Map();  // corners -> agent ids
  for (const a of agents) {
    const { min, max } = a.mission_area;
    assert.ok(min.every((v, i) => v < max[i]), `agent ${a.id}: ${JSON.stringify(a.mission_area)}`);
    const key = JSON.stringify([min, max]);
    expected.set(key, [...(expected.get(key) || []), a.id].sort((x, y) => x - y));
  }
  const drawn = await waitFor('a box per distinct area, naming its agents', async () => {
    const areas = (await state()).missionAreas;
    const got = new Map(areas.map((b) => [JSON.stringify([b.min, b.max]), b.agents]));
    const same = got.size === expected.size
      && [...expected].every(([k, ids]) => JSON.stringify(got.get(k)) === JSON.stringify(ids));
    return same ? areas : null;
  }, 30000);
  assert.equal((await state()).missionAreasShown, drawn.length);
  for (const a of agents) {
    const cell = page.getByTestId(`agent-area-${a.id}`);
    assert.equal(await cell.textContent(), `${fmtPoint(a.mission_area.min)} – ${fmtPoint(a.mission_area.max)}`);
    if (expected.get(JSON.stringify([a.mission_area.min, a.mission_area.max])).length > 1) {
      assert.match(await cell.getAttribute('title'), /shared with/);
    }
  }
  // The layer's switch hides and shows the boxes.
  const toggle = page.getByTestId('layer-areas');
  await toggle.uncheck();
  assert.equal((await state()).missionAreasShown, 0);
  await toggle.check();
  assert.equal((await state()).missionAreasShown, drawn.length);
  await page.screenshot({ path: join(artifacts, 'dashboard-areas.png') });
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

test('goto to a point clicked in the view is previewed, confirmed and acknowledged', async (t) => {
  const id = 2;  // UGV 2 (UGV 1 took a frontier above)
  const frontiers = page.getByTestId('layer-frontiers');
  // Frontiers hidden: a click near one would choose it instead of the point.
  await frontiers.uncheck();
  try {
    // No frontier inspector over the view; the view flies to the UGV (and
    // stops following the map, so that it holds still for the click).
    await page.evaluate(() => window.sightline.selectFrontier(null));
    await page.getByTestId(`agent-card-${id}`).locator('.agent-name').dblclick();
    await page.getByTestId(`agent-goto-${id}`).click();
    await waitFor('goto armed', async () => (await state()).gotoArmed);
    assert.match(await page.getByTestId('goto-banner').textContent(), /Goto for UGV 2/);

    // The target: a node of UGV 2's own trajectory a few metres from it (a
    // point on the map it has been to), where the canvas takes the click.
    // Its screen position comes from the scene's camera (worldToClient),
    // once the view holds still.
    let previous = null;
    const target = await waitFor('a trajectory node of UGV 2 on screen, the view still', async () => {
      const found = await page.evaluate((agentId) => {
        const s = window.sightline;
        const a = s.store.agents.get(agentId);
        if (!a || !Array.isArray(a.position)) return null;
        const canvas = document.querySelector('[data-testid=scene-canvas]');
        let best = null;
        for (const n of s.store.nodes.values()) {
          if (n.agent !== agentId || n.kind !== 'trajectory') continue;
          const d = Math.hypot(...n.position.map((c, i) => c - a.position[i]));
          if (d < 1.5 || d > 10) continue;
          const c = s.worldToClient(n.position);
          if (!c || document.elementFromPoint(c.x, c.y) !== canvas) continue;
          if (!best || Math.abs(d - 4) < Math.abs(best.d - 4)) best = { id: n.id, position: n.position, client: c, d };
        }
        return best;
      }, id);
      const still = found && previous && found.id === previous.id
        && Math.hypot(found.client.x - previous.client.x, found.client.y - previous.client.y) < 0.5;
      previous = found;
      return still ? found : null;
    }, 60000, 250);
    await page.mouse.click(target.client.x, target.client.y);

    // The confirm dialog names the robot and the point; the preview marks it.
    const dialog = page.getByTestId('confirm-dialog');
    await dialog.waitFor({ state: 'visible' });
    assert.equal(await dialog.getAttribute('data-agent'), String(id));
    const m = /^point:(-?[\d.]+),(-?[\d.]+),(-?[\d.]+)$/.exec(await dialog.getAttribute('data-target'));
    assert.ok(m, `a point target: ${await dialog.getAttribute('data-target')}`);
    // The preview marks the point (the target's full precision; the
    // dialog's data-target has two decimals).
    const { point } = (await state()).gotoPreview;
    assert.ok(point && near(point, m.slice(1).map(Number), 0.01), `preview at ${point}, target ${m[0]}`);
    // The node clicked, or one drawn within a few pixels of it.
    assert.ok(near(point, target.position, 1.0), `${point} is not near the node at ${target.position}`);
    const message = await page.getByTestId('confirm-message').textContent();
    assert.equal(message, `Send UGV 2 to ${fmtPoint(point)}?`);
    const detail = await waitFor('the route preview', async () => {
      const text = await dialog.locator('.confirm-detail').textContent();
      return /^Planning/.test(text) ? null : text;
    });
    assert.match(detail, /^(Route on the merged map: [\d.]+ m|No route known)/, detail);
    if (detail.startsWith('Route')) assert.ok((await state()).gotoPreview.routePoints >= 2, 'the route is drawn');
    await page.screenshot({ path: join(artifacts, 'dashboard-goto-point.png') });

    const before = await mission.api('/api/v1/commands?limit=100');
    await page.getByTestId('confirm-ok').click();
    await dialog.waitFor({ state: 'hidden' });
    assert.equal((await state()).gotoPreview.point, null, 'the preview is cleared');
    const command = await waitFor('the goto on the server', async () => {
      const list = await mission.api('/api/v1/commands?limit=100');
      return list.items.find((c) => c.agent === id && c.kind === 'goto_point'
        && !before.items.some((b) => b.id === c.id));
    });
    assert.ok(near(command.params.point, point, 0.002), JSON.stringify(command.params));
    // Acknowledged: accepted by the agent (it may have ended already).
    const acknowledged = await waitFor('UGV 2 to acknowledge the goto', async () => {
      const c = await mission.api(`/api/v1/commands/${command.id}`);
      return ['created', 'sent'].includes(c.state) ? null : c;
    }, 60000);
    assert.ok(acknowledged.accepted_s !== null,
      `UGV 2 did not take the goto: ${acknowledged.state} (${acknowledged.reason})`);
    const entry = page.getByTestId(`command-${command.id}`);
    await waitFor('the page to show it accepted', async () =>
      ['accepted', 'completed', 'failed'].includes(await entry.getAttribute('data-state'))
      && (await entry.locator('.step-accepted').count()) === 1, 30000);
    // The lifecycle to its end, completed, on the server and on the page
    // (not under the sanitizers: the simulator runs far below its 2x there).
    // A trajectory node is a place UGV 2 drove through. (The node once judged
    // arrival from the sensor, 0.7 m above the base the agent stops by, and
    // acknowledged a stop 0.72 m from a point on the floor as failed.)
    if (!process.env.SIGHTLINE_SANITIZED) {
      const final = await waitFor('the goto to end', async () => {
        const c = await mission.api(`/api/v1/commands/${command.id}`);
        return ['completed', 'failed'].includes(c.state) ? c : null;
      }, 120000, 250);
      const at = (await mission.api(`/api/v1/agents/${id}`)).position;
      t.diagnostic(`goto ${final.state}${final.reason ? ` (${final.reason})` : ''}; UGV 2 at `
        + `${fmtPoint(at)}, ${Math.hypot(at[0] - point[0], at[1] - point[1]).toFixed(2)} m from the point across`);
      assert.equal(final.state, 'completed', `the goto ended ${final.state}: ${final.reason}`);
      await waitFor(`the page to show it ${final.state}`, async () =>
        (await entry.getAttribute('data-state')) === final.state, 30000);
    }
  } finally {
    await page.keyboard.press('Escape');  // (a dialog left open by a failure)
    await frontiers.check();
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
