// The 3D view's toolbar: reset view, layer switches, how frontiers are
// sized, and the height band (two sliders over the map's height) that hides
// the floors above or below the one being looked at.

import { setText } from './util.js';

export class ViewToolbar {
  constructor({ root, scene }) {
    this.scene = scene;
    this.low = root.querySelector('[data-testid=clip-min]');
    this.high = root.querySelector('[data-testid=clip-max]');
    this.label = root.querySelector('.clip-value');
    this.range = [0, 3];  // the sliders' extent (metres), from the map's bounds

    root.querySelector('[data-testid=scene-reset-view]').addEventListener('click', () => scene.fitView());
    for (const box of root.querySelectorAll('input[data-layer]')) {
      box.addEventListener('change', () => scene.setLayerVisible(box.dataset.layer, box.checked));
    }
    const size = root.querySelector('[data-testid=frontier-size-mode]');
    size.addEventListener('change', () => scene.setFrontierSizeMode(size.value));
    this.low.addEventListener('input', () => this.onSlide(this.low));
    this.high.addEventListener('input', () => this.onSlide(this.high));
    scene.addEventListener('bounds', (e) => this.setRange(e.detail.min.z, e.detail.max.z));
    // Both sliders start at their ends: nothing clipped.
    for (const s of [this.low, this.high]) {
      s.min = String(this.range[0]);
      s.max = String(this.range[1]);
    }
    this.low.value = String(this.range[0]);
    this.high.value = String(this.range[1]);
    this.apply();
  }

  // New map heights: a slider at its end stays at the (new) end.
  setRange(zMin, zMax) {
    const lo = Math.floor(zMin) - 1;
    const hi = Math.ceil(zMax) + 1;
    const lowAtEnd = Number(this.low.value) <= this.range[0];
    const highAtEnd = Number(this.high.value) >= this.range[1];
    this.range = [lo, hi];
    for (const s of [this.low, this.high]) {
      s.min = String(lo);
      s.max = String(hi);
    }
    if (lowAtEnd) this.low.value = String(lo);
    if (highAtEnd) this.high.value = String(hi);
    this.apply();
  }

  onSlide(moved) {
    // The band never inverts: the other slider gives way.
    if (Number(this.low.value) > Number(this.high.value)) {
      if (moved === this.low) this.high.value = this.low.value;
      else this.low.value = this.high.value;
    }
    this.apply();
  }

  apply() {
    const lo = Number(this.low.value);
    const hi = Number(this.high.value);
    const lowOpen = lo <= this.range[0];
    const highOpen = hi >= this.range[1];
    // A slider at its end does not clip: data beyond the map's current
    // extent (a robot climbing higher) stays visible.
    this.scene.setClip(lowOpen ? -1e6 : lo, highOpen ? 1e6 : hi);
    let text = `${lo.toFixed(1)} – ${hi.toFixed(1)} m`;
    if (lowOpen && highOpen) text = 'all heights';
    else if (lowOpen) text = `below ${hi.toFixed(1)} m`;
    else if (highOpen) text = `above ${lo.toFixed(1)} m`;
    setText(this.label, text);
  }
}
