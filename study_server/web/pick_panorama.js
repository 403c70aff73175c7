// percal pick --panoramas: ground spots on equirectangular panoramas. Longitude is 0 at the
// image's centre column and grows to the right, latitude is 0 on the middle row and grows
// upwards (stimuli/ground_picks.h); the server checks and saves each panorama's whole list.
'use strict';
(function () {
  const $ = (id) => document.getElementById(id);
  let panoramas = [];
  let index = 0;
  const lonOf = (x, w) => x / w * 360 - 180;
  const latOf = (y, h) => 90 - y / h * 180;
  const xOf = (lon, w) => (lon + 180) / 360 * w;
  const yOf = (lat, h) => (90 - lat) / 180 * h;
  function draw() {
    const img = $('pano'), p = panoramas[index], root = $('spots');
    root.textContent = '';
    if (!img.naturalWidth) return;
    const w = img.clientWidth, h = img.clientHeight;
    $('horizon').style.top = (h / 2) + 'px';
    $('horizon').style.width = w + 'px';
    p.picks.forEach((s, k) => {
      // The spot's extent on the image: radius in latitude, radius / cos(lat) in longitude.
      const ry = s.radius_deg / 180 * h, rx = Math.min(w / 2, s.radius_deg / Math.max(0.05, Math.cos(s.lat_deg * Math.PI / 180)) / 360 * w);
      const el = document.createElement('div');
      el.className = 'pick-spot';
      el.title = 'lon ' + s.lon_deg + ', lat ' + s.lat_deg + ', radius ' + s.radius_deg + ' (click to remove)';
      el.style.left = (xOf(s.lon_deg, w) - rx) + 'px';
      el.style.top = (yOf(s.lat_deg, h) - ry) + 'px';
      el.style.width = (2 * rx) + 'px';
      el.style.height = (2 * ry) + 'px';
      el.dataset.index = k;
      el.addEventListener('click', async (e) => {
        e.stopPropagation();
        const picks = p.picks.filter((_, i) => i !== k);
        if (await save(p.name, picks)) { p.picks = picks; draw(); }
      });
      root.appendChild(el);
    });
    $('pick-count').textContent = p.picks.length + ' spots';
  }
  function show(i) {
    index = (i + panoramas.length) % panoramas.length;
    $('pano-name').textContent = panoramas[index].name;
    $('pano-index').textContent = (index + 1) + ' / ' + panoramas.length;
    $('pano').onload = draw;
    $('pano').src = '/api/panorama/' + encodeURIComponent(panoramas[index].name);
    draw();
  }
  async function save(name, picks) {
    const res = await fetch('/api/picks', {method: 'POST', headers: {'Content-Type': 'application/json'},
      body: JSON.stringify({panorama: name, picks})});
    const data = await res.json();
    $('save-status').textContent = res.ok ? 'saved' : data.error;
    return res.ok;
  }
  $('pano').addEventListener('click', async (e) => {
    const img = $('pano'), rect = img.getBoundingClientRect();
    const round = (v) => Math.round(v * 10) / 10;
    const spot = {lon_deg: round(lonOf(e.clientX - rect.left, rect.width)), lat_deg: round(latOf(e.clientY - rect.top, rect.height)),
                  radius_deg: Number($('radius').value)};
    const p = panoramas[index], picks = p.picks.concat([spot]);
    if (await save(p.name, picks)) { p.picks = picks; draw(); }
  });
  $('radius').addEventListener('input', () => { $('radius-text').textContent = $('radius').value; });
  $('next').addEventListener('click', () => show(index + 1));
  $('prev').addEventListener('click', () => show(index - 1));
  window.addEventListener('resize', draw);
  document.addEventListener('keydown', (e) => {
    if (e.key === 'n') show(index + 1);
    else if (e.key === 'p') show(index - 1);
  });
  fetch('/api/panoramas').then((r) => r.json()).then((list) => { panoramas = list; show(0); });
})();
