"""The participant's pages (Jinja templates, autoescaped) and the ranking script.

No word of the page may be a method's name (the tests search for them), not even in the CSS.

The ranking page shows the scene, the object and the candidates by letter only. Click (or
press a candidate's letter) in order of preference, most preferred first; click a ranked
candidate (or press Backspace) to take it back; Enter submits once all are ranked.
"""

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1400px; margin: 1.5em auto;
       padding: 0 1em; color: #222; }
.progress { background: #e4e4e4; height: 10px; border-radius: 5px; }
.progress > div { background: #4c72b0; height: 10px; border-radius: 5px; }
.scene img { max-width: 360px; width: 100%; }
.candidates { display: flex; flex-wrap: wrap; gap: 12px; padding: 0; }
.cand { position: relative; border: 3px solid #ccc; border-radius: 6px; background: #fff;
        padding: 4px; cursor: pointer; font: inherit; }
.cand img { display: block; width: 240px; max-width: 40vw; }
.cand[aria-pressed="true"] { border-color: #4c72b0; }
.cand:focus { outline: 3px solid #f0a030; }
.letter { display: block; font-weight: bold; padding-left: 0.3em; }
.badge { position: absolute; top: 8px; right: 8px; background: #4c72b0; color: #fff;
         border-radius: 50%; width: 2em; height: 2em; line-height: 2em; text-indent: 0.7em;
         font-weight: bold; }
.badge:empty { display: none; }
#error { color: #b00020; }
button.action { font-size: 1.05em; padding: 0.4em 1em; margin-right: 0.5em; }
"""

_HEAD = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Where could it go?</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>{{ style | safe }}</style></head><body>
"""

INTRO = _HEAD + """
<h1>Where could an object go?</h1>
<p>You will see {{ n }} photos of rooms. For each, a short phrase names an object
(for example "cushion") and several pictures highlight, in green, places where a computer
suggests the object could be put down.</p>
<p>Rank the suggestions from the one you find most sensible to the least: click them in
that order (or press their letters). There are no right or wrong answers; go with your
first impression. It takes a few minutes.</p>
<form method="post" action="/start"><button class="action" id="start" type="submit">
Start</button></form>
</body></html>
"""

DONE = _HEAD + """
<h1>Thank you!</h1>
<p id="done">You have ranked all {{ n }} photos. Your answers are saved; you can close
this page.</p>
</body></html>
"""

RANK = _HEAD + """
<div class="progress" role="progressbar" aria-valuemin="0" aria-valuemax="{{ total }}"
     aria-valuenow="{{ done }}"><div style="width: {{ percent }}%"></div></div>
<p id="progress-text">Photo {{ done + 1 }} of {{ total }}</p>
<h1>Where could a <span id="object">{{ item.object_name }}</span> go?</h1>
<div class="scene"><img src="/media/{{ item.item_id }}/image.jpg" alt="the room"></div>
<p>Click the suggestions (or press their letters) from most to least sensible.
Click a ranked one, or press Backspace, to take it back.</p>
<div class="candidates" id="candidates">
{% for c in item.candidates %}
  <button type="button" class="cand" data-id="{{ c }}" aria-pressed="false"
          aria-label="suggestion {{ c }}">
    <img src="/media/{{ item.item_id }}/{{ c }}.jpg" alt="suggestion {{ c }}">
    <span class="letter">{{ c }}</span><span class="badge"></span>
  </button>
{% endfor %}
</div>
<p>Your order: <span id="order">(none yet)</span></p>
<p><button type="button" class="action" id="reset">Start over</button>
<button type="button" class="action" id="submit" disabled>Submit and continue</button></p>
<p id="error" role="alert"></p>
<p><small>To continue later, keep this page's address: it is your personal link.</small></p>
<script>
const item = {{ item.item_id | tojson }};
const answerUrl = {{ answer_url | tojson }};
const buttons = Array.from(document.querySelectorAll(".cand"));
let order = [];
function draw() {
  for (const b of buttons) {
    const k = order.indexOf(b.dataset.id);
    b.setAttribute("aria-pressed", k >= 0 ? "true" : "false");
    b.querySelector(".badge").textContent = k >= 0 ? String(k + 1) : "";
  }
  document.getElementById("order").textContent = order.length ? order.join(" > ") :
    "(none yet)";
  document.getElementById("submit").disabled = order.length !== buttons.length;
}
function toggle(id) {
  const k = order.indexOf(id);
  if (k >= 0) order.splice(k, 1); else order.push(id);
  draw();
}
async function submit() {
  if (order.length !== buttons.length) return;
  document.getElementById("submit").disabled = true;
  const error = document.getElementById("error");
  try {
    const response = await fetch(answerUrl, {method: "POST",
      headers: {"Content-Type": "application/json"},
      body: JSON.stringify({item: item, ranking: order})});
    const reply = await response.json();
    if (!response.ok) throw new Error(reply.error || response.statusText);
    window.location.assign(reply.next);
  } catch (e) {
    error.textContent = "Not saved: " + e.message + " Please try again.";
    draw();
  }
}
for (const b of buttons) b.addEventListener("click", () => toggle(b.dataset.id));
document.getElementById("reset").addEventListener("click", () => { order = []; draw(); });
document.getElementById("submit").addEventListener("click", submit);
document.addEventListener("keydown", (e) => {
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  const letter = e.key.toUpperCase();
  if (buttons.some((b) => b.dataset.id === letter)) { toggle(letter); e.preventDefault(); }
  else if (e.key === "Backspace" && order.length) { order.pop(); draw(); e.preventDefault(); }
  else if (e.key === "Enter" && order.length === buttons.length) {
    submit(); e.preventDefault();
  }
});
draw();
</script>
</body></html>
"""

ADMIN = _HEAD + """
<h1>Study progress</h1>
<ul>
<li>participants started: {{ progress.participants }}, finished: {{ progress.finished }}</li>
<li>answers: {{ progress.answers }} (per image: {{ progress.answers_per_image_min }} to
{{ progress.answers_per_image_max }})</li>
</ul>
<p><a href="/admin/answers.csv?token={{ token }}">every answer (CSV)</a></p>
<pre id="results">{{ results }}</pre>
</body></html>
"""
