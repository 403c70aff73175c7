// percal participant client: consent, preloading, 2AFC trials, durable answer queue.
// Answers are queued in localStorage and sent in order until the server acknowledges them
// (it commits before answering); each carries a client-generated id, so retries are idempotent.
'use strict';
(function () {
  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(window.location.search);
  let config = null;
  let texts = {};
  let hit = null;          // {hit_id, items, total, next_position}
  let position = 0;        // next pair to show
  let images = [];         // preloaded Image pairs per position
  let shownAt = null;      // performance.now() when both images of the pair were on screen
  let completion = null;
  let sending = false;
  let backoff = 0;

  function show(id) {
    for (const s of ['landing', 'loading', 'trial', 'end']) $(s).hidden = s !== id;
  }
  function paragraphs(el, value) {
    el.textContent = '';
    for (const t of [].concat(value || [])) {
      const p = document.createElement('p');
      p.textContent = t;
      el.appendChild(p);
    }
  }
  function status(text) {
    $('status-line').hidden = !text;
    $('status-line').textContent = text || '';
  }
  function randomId() {
    if (window.crypto && crypto.randomUUID) return crypto.randomUUID();
    const b = new Uint8Array(16);
    crypto.getRandomValues(b);
    return Array.from(b, (x) => x.toString(16).padStart(2, '0')).join('');
  }

  // Who is taking part, from the recruitment platform's URL parameters.
  function identity() {
    if (params.has('assignmentId')) {
      return {recruitment: 'mturk', assignment_id: params.get('assignmentId'), worker_id: params.get('workerId'),
              hit_id: params.get('hitId'), turk_submit_to: params.get('turkSubmitTo')};
    }
    if (params.has('PROLIFIC_PID')) {
      return {recruitment: 'prolific', prolific_pid: params.get('PROLIFIC_PID'), study_id: params.get('STUDY_ID'),
              session_id: params.get('SESSION_ID')};
    }
    let code = params.get('participant');
    if (!code) {
      code = localStorage.getItem('percal:anonymous') || ('anon-' + randomId().replace(/-/g, '').slice(0, 20));
      localStorage.setItem('percal:anonymous', code);
    }
    return {recruitment: 'lab', participant: code};
  }
  const who = identity();
  const whoKey = 'percal:' + who.recruitment + ':' + (who.worker_id || who.prolific_pid || who.participant);
  // The resume secret the server issued with this participant's first session: resuming,
  // answering and feedback need it, so only this browser can continue the HIT.
  const secretKey = whoKey + ':secret';
  // Made here before the first session, so a retry after a lost reply is the same session.
  const secret = () => {
    let s = localStorage.getItem(secretKey);
    if (!s) {
      s = randomId().replace(/-/g, '').slice(0, 32).padEnd(32, '0');
      localStorage.setItem(secretKey, s);
    }
    return s;
  };

  async function postJson(url, body) {
    const res = await fetch(url, {method: 'POST', headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body)});
    let data = null;
    try { data = await res.json(); } catch (e) { data = {error: 'unreadable reply'}; }
    return {status: res.status, data};
  }

  function isMobile() {
    return /Mobi|Android|iPhone|iPad|iPod/i.test(navigator.userAgent);
  }
  function windowProblem() {
    if (config.block_mobile && isMobile()) return texts.mobile_message;
    if (window.innerWidth < config.min_window_width || window.innerHeight < config.min_window_height)
      return texts.small_window_message.replace('{w}', config.min_window_width).replace('{h}', config.min_window_height);
    return null;
  }
  function updateLandingNotice() {
    const preview = who.recruitment === 'mturk' && who.assignment_id === 'ASSIGNMENT_ID_NOT_AVAILABLE';
    const problem = preview ? texts.preview_message : windowProblem();
    $('landing-notice').hidden = !problem;
    $('landing-notice').textContent = problem || '';
    $('start').disabled = !!problem;
    $('start').hidden = preview;
  }

  function landing() {
    $('title').textContent = texts.title;
    paragraphs($('consent'), texts.consent);
    paragraphs($('instructions'), texts.instructions);
    $('landing-question').textContent = texts.question;
    $('start').textContent = texts.start_button;
    updateLandingNotice();
    window.addEventListener('resize', updateLandingNotice);
    show('landing');
  }

  // --- answer queue (survives reloads) ---
  const queueKey = () => 'percal:queue:' + hit.hit_id;
  const loadQueue = () => JSON.parse(localStorage.getItem(queueKey()) || '[]');
  const saveQueue = (q) => localStorage.setItem(queueKey(), JSON.stringify(q));

  async function flush() {
    if (sending) return;
    sending = true;
    try {
      for (;;) {
        const q = loadQueue();
        if (!q.length) break;
        let r;
        try {
          r = await postJson('/api/answer', Object.assign({}, q[0], {secret: secret()}));
        } catch (e) {
          r = {status: 0, data: {error: String(e)}};
        }
        if (r.status === 200) {
          const rest = loadQueue().filter((a) => a.client_answer_id !== q[0].client_answer_id);
          saveQueue(rest);
          backoff = 0;
          status(rest.length ? texts.saving : '');
          if (r.data.done) finish(r.data.completion);
          continue;
        }
        if (r.status === 0 || r.status === 429 || r.status >= 500) {
          backoff = Math.min(config.retry_max_ms, backoff ? backoff * 2 : config.retry_initial_ms);
          status(texts.offline);
          await new Promise((ok) => setTimeout(ok, backoff));
          continue;
        }
        // A refusal the client cannot fix by retrying: say so, keep the answer for the record.
        status('');
        fatal((r.data && r.data.error) || ('error ' + r.status));
        break;
      }
    } finally {
      sending = false;
    }
  }

  function fatal(message) {
    show('loading');
    $('loading-text').textContent = '';
    $('loading-error').hidden = false;
    $('loading-error').textContent = message;
  }

  function preload(items) {
    show('loading');
    $('loading-text').textContent = texts.loading;
    let loaded = 0;
    const total = items.length * 2;
    const one = (url) => new Promise((ok, fail) => {
      const img = new Image();
      img.onload = () => {
        // Native size (CSS pixels), never more than max_image_scale times it; CSS shrinks it to fit.
        img.style.width = (img.naturalWidth * (config.max_image_scale || 1)) + 'px';
        loaded++; $('loading-progress').value = loaded / total; ok(img);
      };
      img.onerror = () => fail(url);
      img.src = url;
      img.alt = '';
    });
    return Promise.all(items.map((it) => Promise.all([one(it.left), one(it.right)])));
  }

  function showPair() {
    if (position >= hit.total) {
      if (completion) return finish(completion);
      show('loading');
      $('loading-text').textContent = texts.saving;
      $('loading-progress').value = 1;
      return;
    }
    show('trial');
    $('trial-question').textContent = texts.question;
    $('progress-bar').style.width = (100 * position / hit.total) + '%';
    shownAt = null;
    $('trial').dataset.position = position;  // for tests and for debugging
    delete $('trial').dataset.ready;
    const [left, right] = images[position];
    $('choice-left').replaceChildren(left);
    $('choice-right').replaceChildren(right);
    const shownPosition = position;
    // Two frames: the images are composited on screen before the clock starts.
    requestAnimationFrame(() => requestAnimationFrame(() => {
      if (position === shownPosition) {
        shownAt = performance.now();
        $('trial').dataset.ready = '1';
      }
    }));
  }

  function answer(side) {
    if (!hit || shownAt === null || position >= hit.total || $('trial').hidden) return;
    const responseMs = performance.now() - shownAt;
    shownAt = null;
    delete $('trial').dataset.ready;
    const item = hit.items[position];
    const q = loadQueue();
    q.push({client_answer_id: randomId(), hit_id: hit.hit_id, position: item.position, stimulus_id: item.stimulus_id,
            chosen_side: side, response_ms: Math.round(responseMs * 10) / 10});
    saveQueue(q);
    position++;
    $('progress-bar').style.width = (100 * position / hit.total) + '%';
    flush();
    showPair();
  }

  function finish(c) {
    completion = c;
    if (position < hit.total) return;
    show('end');
    status('');
    $('end-title').textContent = texts.end_message;
    endPage(c, '');
    $('feedback-block').hidden = false;
  }

  function endPage(c, message) {
    show('end');
    if (message) $('end-message').textContent = message;
    if (!c) return;
    if (!c.passed_checks && c.recruitment === 'prolific') $('end-message').textContent = texts.failed_checks_message;
    $('code-block').hidden = false;
    $('code-label').textContent = texts.code_label;
    $('completion-code').textContent = c.code;
    if (c.recruitment === 'mturk') {
      $('mturk-form').action = c.submit_url;
      $('mturk-assignment').value = c.assignment_id;
      $('mturk-code').value = c.code;
      $('mturk-form').hidden = false;
    } else if (c.recruitment === 'prolific') {
      $('prolific-anchor').href = c.redirect_url;
      $('prolific-link').hidden = false;
      setTimeout(() => { window.location.href = c.redirect_url; }, 1500);
    }
  }

  async function start() {
    localStorage.setItem(whoKey + ':consented', '1');
    show('loading');
    $('loading-text').textContent = texts.loading;
    let r;
    try {
      r = await postJson('/api/session', Object.assign({}, who, {secret: secret()}));
    } catch (e) {
      return fatal(texts.offline);
    }
    if (r.status !== 200) return fatal(r.data.error || ('error ' + r.status));
    const s = r.data;
    if (s.secret) localStorage.setItem(secretKey, s.secret);
    if (s.status === 'already_done') return endPage(s.completion, texts.already_done_message);
    if (s.status === 'targets_met') return endPage(null, texts.targets_met_message);
    if (s.status === 'rejected') return endPage(s.completion, texts.rejected_message);
    hit = s.hit;
    // Answers queued before a reload count as given: resume after them.
    const pending = loadQueue().filter((a) => a.position >= hit.next_position);
    saveQueue(pending);
    position = hit.next_position + pending.length;
    try {
      images = await preload(hit.items);
    } catch (url) {
      return fatal(texts.image_error);
    }
    flush();
    showPair();
  }

  document.addEventListener('keydown', (e) => {
    if (e.repeat || e.ctrlKey || e.metaKey || e.altKey) return;
    const k = e.key.toLowerCase();
    if (k === 'f' || e.key === 'ArrowLeft') answer('left');
    else if (k === 'j' || e.key === 'ArrowRight') answer('right');
    else return;
    e.preventDefault();
  });
  $('choice-left').addEventListener('click', () => answer('left'));
  $('choice-right').addEventListener('click', () => answer('right'));
  $('start').addEventListener('click', start);
  $('feedback-send').addEventListener('click', async () => {
    const r = await postJson('/api/feedback', {hit_id: hit.hit_id, secret: secret(), text: $('feedback').value});
    $('feedback-status').textContent = r.status === 200 ? 'Thank you.' : (r.data.error || 'not sent');
  });

  fetch('/api/config').then((r) => r.json()).then((c) => {
    config = c;
    texts = c.texts;
    document.title = texts.title;
    const preview = who.recruitment === 'mturk' && who.assignment_id === 'ASSIGNMENT_ID_NOT_AVAILABLE';
    if (!preview && localStorage.getItem(whoKey + ':consented') && !windowProblem()) start();
    else landing();
  }).catch(() => fatal('The study server cannot be reached. Please reload the page.'));
})();
