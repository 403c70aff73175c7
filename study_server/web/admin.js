'use strict';
(function () {
  const $ = (id) => document.getElementById(id);
  $('export-csv').href = percalAdmin.withToken('/admin/api/export?format=csv');
  $('export-json').href = percalAdmin.withToken('/admin/api/export?format=json');
  async function refresh() {
    try {
      const s = await percalAdmin.get('/admin/api/summary');
      $('admin-error').hidden = true;
      const hits = s.participants.reduce((n, p) => n + p.hits_completed, 0);
      $('overview').textContent = s.trials_at_target + ' of ' + s.trials + ' trial stimuli have ' + s.target_answers_per_stimulus +
        ' valid answers; ' + s.participants.length + ' participants, ' + hits + ' completed HITs' + (s.targets_met ? ' (targets met)' : '');
      percalAdmin.table($('stimuli-table'), s.stimuli, ['id', 'kind', 'experiment', 'perturbed', 'valid_answers', 'answers', 'in_flight']);
      percalAdmin.table($('accuracy-table'), s.accuracy.map((a) => Object.assign({}, a, {accuracy: (100 * a.accuracy).toFixed(1) + ' %'})),
        ['parameter', 'error', 'stimuli', 'answers', 'chose_gt', 'accuracy']);
      // HITs that hold their items without any answer yet; each lapses hit.reservation_minutes after it was made.
      const idle = s.idle_reservations || [];
      $('idle-overview').textContent = idle.length + ' active HITs without an answer hold ' +
        idle.reduce((n, h) => n + h.n_items, 0) + ' items' + (idle.length ? '' : '.');
      percalAdmin.table($('idle-table'), idle, ['hit_id', 'recruitment', 'worker_id', 'created_at', 'n_items', 'lapses_in_seconds']);
      percalAdmin.table($('participants-table'), s.participants.map((p) => Object.assign({}, p, {
        state: p.rejected ? 'rejected' : p.hits_active ? 'in progress' : p.hits_completed ? 'completed' : 'started',
        sentinel_accuracy: p.sentinels ? p.sentinels_correct + '/' + p.sentinels : ''})),
        ['id', 'recruitment', 'external_id', 'state', 'hits_completed', 'answers', 'sentinel_accuracy', 'reject_reason', 'created_at', 'user_agent', 'feedback']);
      percalAdmin.table($('flag-counts'), s.flag_counts, ['reason', 'answers']);
      percalAdmin.table($('flagged-table'), s.flagged_answers, ['answer_id', 'worker_id', 'stimulus_id', 'position', 'response_ms', 'server_response_ms', 'flag_reasons', 'participant_rejected']);
    } catch (e) {
      $('admin-error').hidden = false;
      $('admin-error').textContent = e.message;
    }
  }
  refresh();
  setInterval(refresh, 5000);
})();
