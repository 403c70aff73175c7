'use strict';
(function () {
  const $ = (id) => document.getElementById(id);
  let stimuli = [];
  const perturbedOf = (s) => (s.perturbed || []).join('+') || 'none';
  const objectOf = (s) => (s.object && s.object.name) || '';
  function options(select, values) {
    for (const v of [...new Set(values)].sort()) {
      const o = document.createElement('option');
      o.textContent = v;
      select.appendChild(o);
    }
  }
  // Quality figures per image (percal render, stimuli/stimulus_quality.h) and the thresholds
  // of percal check-set (QualityThresholds there).
  const limits = {object_pixels: 150, object_clipped: 0.05, shading_range: 0.15, background_clipped: 0.25, noise_rms: 3.0,
                  speckle: 0.001, object_at_edge: 0};
  const lowIsBad = {shading_range: true, object_pixels: true};
  const quality = (s, which) => (s.quality && s.quality[which]) || null;
  const failing = (q) => !q || Object.keys(limits).some((k) => (lowIsBad[k] ? q[k] < limits[k] : q[k] > limits[k]));
  // The pair's worse image for a figure (absent figures sort last).
  function worst(s, key) {
    const v = ['gt', 'perturbed'].map((w) => quality(s, w)).filter(Boolean).map((q) => q[key]);
    if (!v.length) return null;
    return lowIsBad[key] ? Math.min(...v) : Math.max(...v);
  }
  function describe(q) {
    if (!q) return 'no quality figures';
    const pct = (v) => (100 * v).toFixed(1) + '%';
    return 'object ' + q.object_pixels + ' px, clipped ' + pct(q.object_clipped) + ', shading ' + q.shading_range.toFixed(2) +
      ' | background clipped ' + pct(q.background_clipped) + ' | noise ' + q.noise_rms.toFixed(1) + ', speckle ' +
      (100 * q.speckle).toFixed(2) + '%' + (q.object_at_edge > 0 ? ' | cut by the frame (' + q.object_at_edge + ' px on its border)' : '');
  }
  function render() {
    const kind = $('filter-kind').value, exp = $('filter-experiment').value, pert = $('filter-perturbed').value;
    const obj = $('filter-object').value, text = $('filter-text').value;
    const shown = stimuli.filter((s) => (!kind || s.kind === kind) && (!exp || s.experiment === exp) &&
      (!pert || perturbedOf(s) === pert) && (!obj || objectOf(s) === obj) && (!text || s.id.includes(text)) &&
      (!$('filter-failing').checked || failing(quality(s, 'gt')) || failing(quality(s, 'perturbed'))));
    const key = $('sort-by').value;
    if (key) {
      const sign = lowIsBad[key] ? 1 : -1;
      shown.sort((a, b) => {
        const va = worst(a, key), vb = worst(b, key);
        if (va === null || vb === null) return (va === null) - (vb === null);
        return sign * (va - vb) || a.id.localeCompare(b.id);
      });
    }
    $('gallery-count').textContent = shown.length + ' of ' + stimuli.length;
    const root = $('gallery');
    root.textContent = '';
    for (const s of shown.slice(0, 200)) {
      const item = document.createElement('div');
      item.className = 'gallery-item';
      item.dataset.id = s.id;
      for (const which of ['gt', 'perturbed']) {
        const fig = document.createElement('figure');
        const img = document.createElement('img');
        img.loading = 'lazy';
        img.src = percalAdmin.withToken('/admin/api/image/' + encodeURIComponent(s.id) + '/' + which);
        const cap = document.createElement('figcaption');
        const q = quality(s, which);
        cap.textContent = (which === 'gt' ? 'ground truth' : 'perturbed') + ': ' + describe(q);
        cap.className = failing(q) ? 'quality-failing' : 'quality-ok';
        fig.append(img, cap);
        item.appendChild(fig);
      }
      const meta = document.createElement('pre');
      meta.textContent = JSON.stringify({id: s.id, kind: s.kind, experiment: s.experiment, sentinel: s.sentinel, object: s.object,
        deltas: s.deltas, gt_camera: s.gt_camera, perturbed_camera: s.perturbed_camera, display_transform: s.display_transform},
        null, 1);
      item.appendChild(meta);
      root.appendChild(item);
    }
  }
  percalAdmin.get('/admin/api/stimuli').then((list) => {
    stimuli = list;
    options($('filter-experiment'), list.map((s) => s.experiment || ''));
    options($('filter-perturbed'), list.map(perturbedOf));
    options($('filter-object'), list.map(objectOf));
    for (const id of ['filter-kind', 'filter-experiment', 'filter-perturbed', 'filter-object', 'filter-text', 'sort-by', 'filter-failing'])
      $(id).addEventListener('input', render);
    render();
  }).catch((e) => {
    $('admin-error').hidden = false;
    $('admin-error').textContent = e.message;
  });
})();
