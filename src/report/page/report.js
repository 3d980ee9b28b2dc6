/* RotoMill report page: the 3D views (charts, saliency, steps, deviation), the chart legend, the
   step slider and the saliency brush. Runs on three.js r111 (bundled before it, global THREE).
   Every number shown comes from the embedded plan.json / verify.json; the page computes colours
   and the brush only. Opening the page with #selftest runs the checks of tests/report_test.cpp
   and writes their results into <pre id="selftest">.
   SPDX-License-Identifier: GPL-3.0-or-later */
(function () {
  'use strict';
  const status = window.rotomill_status;
  status.marks = { script_ms: performance.now() };
  const data = JSON.parse(document.getElementById('rotomill-data').textContent);
  status.marks.data_ms = performance.now();
  const plan = data.plan;
  const $ = (id) => document.getElementById(id);

  // ---- decoding the packed meshes (display_mesh.h) ----------------------------------------
  function bytes_of(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
    return out;
  }
  function positions_of(m) {
    const q = new Uint16Array(bytes_of(m.positions).buffer);
    const p = new Float32Array(q.length);
    for (let i = 0; i < q.length; i += 3) {
      p[i] = m.min[0] + q[i] * m.step[0];
      p[i + 1] = m.min[1] + q[i + 1] * m.step[1];
      p[i + 2] = m.min[2] + q[i + 2] * m.step[2];
    }
    return p;
  }
  function indices_of(m) {
    const b = bytes_of(m.indices).buffer;
    return m.index_bytes === 2 ? new Uint16Array(b) : new Uint32Array(b);
  }
  function geometry_of(m) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(positions_of(m), 3));
    g.setIndex(new THREE.BufferAttribute(indices_of(m), 1));
    g.computeBoundingSphere();
    return g;
  }
  function set_colors(geometry, colors) {
    const attr = geometry.getAttribute('color');
    if (attr && attr.array.length === colors.length) {
      attr.array.set(colors);
      attr.needsUpdate = true;
    } else {
      geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    }
  }
  function matrix_of(rows) {
    const m = new THREE.Matrix4();
    m.set(rows[0][0], rows[0][1], rows[0][2], rows[0][3], rows[1][0], rows[1][1], rows[1][2], rows[1][3],
          rows[2][0], rows[2][1], rows[2][2], rows[2][3], rows[3][0], rows[3][1], rows[3][2], rows[3][3]);
    return m;
  }
  const fmt = (x, digits) => (x === null || x === undefined) ? '–' : Number(x).toFixed(digits === undefined ? 1 : digits);

  // ---- colour scales ------------------------------------------------------------------------
  function ramp(stops, t) {
    t = Math.min(1, Math.max(0, t));
    const x = t * (stops.length - 1), i = Math.min(stops.length - 2, Math.floor(x)), f = x - i;
    return [0, 1, 2].map((k) => stops[i][k] + f * (stops[i + 1][k] - stops[i][k]));
  }
  const saliency_stops = [[0.18, 0.2, 0.5], [0.15, 0.55, 0.62], [0.95, 0.85, 0.25], [0.85, 0.15, 0.1]];
  const paint_stops = [[0.82, 0.82, 0.8], [0.95, 0.5, 0.1], [0.8, 0.05, 0.35]];
  // Deviation: blue for gouges, green within the tolerance, red for material left.
  function deviation_color(v, tol, span) {
    if (Math.abs(v) <= tol) return [0.25, 0.72, 0.35];
    const t = Math.min(1, (Math.abs(v) - tol) / Math.max(span - tol, 1e-9));
    return v > 0 ? ramp([[0.6, 0.8, 0.3], [0.95, 0.8, 0.2], [0.85, 0.12, 0.1]], t)
                 : ramp([[0.3, 0.75, 0.75], [0.2, 0.45, 0.9], [0.2, 0.1, 0.65]], t);
  }
  const css = (c) => 'rgb(' + c.map((x) => Math.round(255 * x)).join(',') + ')';

  // ---- scene ----------------------------------------------------------------------------------
  const viewer = $('viewer');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    viewer.textContent = 'This browser cannot show WebGL: the 3D views are unavailable; the tables below are complete.';
    status.errors.push('webgl: ' + e.message);
    return;
  }
  renderer.setPixelRatio(1);
  viewer.appendChild(renderer.domElement);
  const canvas = renderer.domElement;
  const background = new THREE.Color(0xf7f7f5);
  const scene = new THREE.Scene();
  scene.background = background;
  const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 10000);
  camera.up.set(0, 0, 1);
  scene.add(camera);
  scene.add(new THREE.AmbientLight(0xffffff, 0.4));
  const head_light = new THREE.DirectionalLight(0xffffff, 0.6);
  head_light.position.set(0.3, 0.5, 1);
  camera.add(head_light);
  const controls = new THREE.OrbitControls(camera, canvas);
  controls.addEventListener('change', render);

  function resize() {
    const w = Math.max(200, viewer.clientWidth), h = Math.max(200, viewer.clientHeight);
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  function render() { renderer.render(scene, camera); }
  function frame(object, direction) {
    const box = new THREE.Box3().setFromObject(object);
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const d = sphere.radius / Math.sin((camera.fov * Math.PI) / 360) * 1.05;
    controls.target.copy(sphere.center);
    camera.position.copy(sphere.center).addScaledVector(direction.clone().normalize(), d);
    camera.near = d / 100;
    camera.far = d * 10;
    camera.updateProjectionMatrix();
    controls.update();
  }

  // The rotary axis: a thin rod along X over the stock's length, in the machine frame.
  const stock_length = plan.stock.length || 100;
  function axis_rod() {
    const g = new THREE.CylinderBufferGeometry(0.25, 0.25, stock_length + 20, 12);
    g.rotateZ(Math.PI / 2);
    const rod = new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color: 0x222222 }));
    const tip = new THREE.Mesh(new THREE.ConeBufferGeometry(1.2, 4, 16).rotateZ(-Math.PI / 2),
                               new THREE.MeshBasicMaterial({ color: 0x222222 }));
    tip.position.x = stock_length / 2 + 12;
    const group = new THREE.Group();
    group.add(rod, tip);
    return group;
  }
  // Matte (no highlight): a lit face keeps its hue, so the chart colours read true.
  const flat = (color, extra) => new THREE.MeshPhongMaterial(Object.assign(
    { color: color, flatShading: true, specular: 0x000000, shininess: 1, side: THREE.DoubleSide }, extra || {}));

  // ---- the segmented model -----------------------------------------------------------------
  const seg_geometry = geometry_of(data.segmentation.mesh);
  const seg_vertices = data.segmentation.mesh.vertices;
  const vertex_chart = new Uint16Array(bytes_of(data.segmentation.chart).buffer);
  const vertex_saliency = data.segmentation.saliency ? bytes_of(data.segmentation.saliency) : null;
  const chart_color = {};
  for (const c of data.chart_colors) chart_color[c.chart] = c.rgb.map((x) => x / 255);
  const seg_mesh = new THREE.Mesh(seg_geometry, flat(0xffffff, { vertexColors: THREE.VertexColors }));
  const charts_group = new THREE.Group();
  charts_group.add(seg_mesh, axis_rod());
  scene.add(charts_group);
  let highlighted = null;  // chart id shown alone, or null

  function color_by_chart() {
    const colors = new Float32Array(3 * seg_vertices);
    for (let v = 0; v < seg_vertices; ++v) {
      const id = vertex_chart[v];
      let c = chart_color[id] || [0.5, 0.5, 0.5];
      if (highlighted !== null && id !== highlighted) c = c.map((x) => 0.55 + 0.4 * x);
      colors.set(c, 3 * v);
    }
    set_colors(seg_geometry, colors);
  }
  function color_by_saliency() {
    const colors = new Float32Array(3 * seg_vertices);
    for (let v = 0; v < seg_vertices; ++v) colors.set(ramp(saliency_stops, vertex_saliency[v] / 255), 3 * v);
    set_colors(seg_geometry, colors);
  }

  // Chart legend: plan.json "charts" with the colours of segmentation.ply.
  function build_legend() {
    const body = $('legend').querySelector('tbody');
    for (const c of plan.charts) {
      const tr = document.createElement('tr');
      tr.dataset.chart = c.id;
      const where = c.kind === 'side' ? 'A ' + fmt(c.a_deg, 1) + '°' : c.kind;
      tr.innerHTML = '<td><span class="swatch"></span></td><td>' + c.id + '</td><td>' + where + '</td><td>' +
        fmt(c.area_mm2, 1) + '</td><td>' + fmt(c.hidden_area_mm2, 2) + '</td>';
      tr.querySelector('.swatch').style.background = css(chart_color[c.id] || [0.5, 0.5, 0.5]);
      tr.title = 'Click to show this chart alone; click again for all';
      tr.addEventListener('click', () => {
        highlighted = highlighted === c.id ? null : c.id;
        for (const row of body.querySelectorAll('tr')) row.classList.toggle('selected', +row.dataset.chart === highlighted);
        color_by_chart();
        render();
      });
      body.appendChild(tr);
    }
  }

  // ---- steps ------------------------------------------------------------------------------
  const steps_group = new THREE.Group();
  scene.add(steps_group);
  // The steps' meshes are decoded when the steps are first shown: the first frame does not wait.
  const target_geometries = [];
  const step_objects = [];
  function build_steps() {
    if (step_objects.length > 0 || data.steps.length === 0) return;
    data.steps.forEach((s) => step_objects.push(build_step(s)));
    build_paths();
    build_collisions();
  }
  // After verify: where each step's holder would cut the target (verify.json's points, the
  // holder's face over those tool positions, in the step's frame), as red points.
  function verify_step(i) {
    const steps = (data.verify && data.verify.steps) || [];
    return steps.find((v) => v.index === plan.steps[i].index);
  }
  let collision_objects = 0;
  function build_collisions() {
    step_objects.forEach((group, i) => {
      const v = verify_step(i);
      const pts = (v && v.holder_collision_points_mm) || [];
      if (pts.length === 0) return;
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(pts.flat()), 3));
      const points = new THREE.Points(g, new THREE.PointsMaterial({ color: 0xe0201a, size: 4, sizeAttenuation: false, depthTest: false }));
      points.name = 'collisions';
      points.renderOrder = 2;
      group.add(points);
      ++collision_objects;
    });
    $('show-collisions').disabled = collision_objects === 0;
  }
  function build_step(s) {
    const group = new THREE.Group();
    const target_geometry = geometry_of(s.target);
    target_geometries.push(target_geometry);
    const target = new THREE.Mesh(target_geometry, flat(s.kind === 'mold' ? 0x8fa7c4 : 0xd6be96));
    target.name = 'target';
    group.add(target);
    if (s.stock) {
      // A stock that is an earlier step's target is drawn from that target, moved into this frame.
      const shared = s.stock.target_of !== undefined;
      const stock = new THREE.Mesh(shared ? target_geometries[s.stock.target_of] : geometry_of(s.stock),
        flat(0x7a8a99, { transparent: true, opacity: 0.22, depthWrite: false }));
      if (shared) {
        stock.matrixAutoUpdate = false;
        stock.matrix.copy(matrix_of(s.stock.matrix));
      }
      stock.name = 'stock';
      stock.renderOrder = 1;
      group.add(stock);
    }
    // The rotary axis as the step frame carries it (along X for a side step).
    const axis = axis_rod();
    axis.matrixAutoUpdate = false;
    axis.matrix.copy(matrix_of(s.transform));
    group.add(axis);
    // The tool comes from +Z in every step frame.
    const box = new THREE.Box3().setFromObject(target);
    const arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 0, -1), new THREE.Vector3(0, 0, box.max.z + 25), 18, 0xc03030, 6, 3);
    group.add(arrow);
    group.visible = false;
    steps_group.add(group);
    return group;
  }
  // Tool paths over their step (the programs' cutting moves, thinned to the page's budget).
  const path_objects = [];
  function build_paths() {
    for (const p of data.paths) {
      if (p.step < 0 || p.step >= step_objects.length) continue;
      const points = positions_of(p.points);
      const runs = new Uint32Array(bytes_of(p.runs).buffer);
      const segs = [];
      let at = 0;
      for (const n of runs) {
        for (let i = 0; i + 1 < n; ++i) {
          for (let k = 0; k < 3; ++k) segs.push(points[3 * (at + i) + k]);
          for (let k = 0; k < 3; ++k) segs.push(points[3 * (at + i + 1) + k]);
        }
        at += n;
      }
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(segs), 3));
      const lines = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: p.program_index % 2 ? 0x1d5fa8 : 0x2a7a3a }));
      lines.name = 'paths';
      step_objects[p.step].add(lines);
      path_objects.push(lines);
    }
    $('show-paths').disabled = path_objects.length === 0;
  }
  let current_step = 0;
  function show_step(i) {
    build_steps();
    current_step = Math.max(0, Math.min(step_objects.length - 1, i));
    step_objects.forEach((g, k) => { g.visible = k === current_step; });
    const s = plan.steps[current_step];
    const show_stock = $('show-stock').checked, show_paths = $('show-paths').checked;
    const show_collisions = $('show-collisions').checked;
    for (const o of step_objects[current_step].children) {
      if (o.name === 'stock') o.visible = show_stock;
      if (o.name === 'paths') o.visible = show_paths;
      if (o.name === 'collisions') o.visible = show_collisions;
    }
    const v = verify_step(current_step);
    const collided = v && v.holder_collision_positions > 0 ?
      '; verify: the holder would cut the target at ' + v.holder_collision_positions + ' positions, up to ' +
      fmt(v.holder_max_depth_mm, 1) + ' mm deep (red).' : '';
    const where = s.kind === 'side' ? ' at A ' + fmt(s.a_deg, 1) + '°' : '';
    $('step-caption').textContent = 'Step ' + (current_step + 1) + ' of ' + plan.steps.length + ': ' + s.kind + where +
      ' — removes ' + fmt(s.volume_removed_mm3, 0) + ' mm³; mills ' + fmt(s.own_area_mm2, 0) + ' mm² of its charts and ' +
      fmt(s.wrong_direction_area_mm2, 1) + ' mm² of others\'. ' + (s.setup || '') + collided;
    for (const row of document.querySelectorAll('#step-list tr[data-step]'))
      row.classList.toggle('selected', +row.dataset.step === current_step);
    $('step-slider').value = current_step;
    render();
  }
  function build_step_list() {
    const body = $('step-list').querySelector('tbody');
    plan.steps.forEach((s, i) => {
      const tr = document.createElement('tr');
      tr.dataset.step = i;
      tr.innerHTML = '<td>' + (i + 1) + '</td><td>' + s.kind + '</td><td>' + (s.kind === 'side' ? fmt(s.a_deg, 1) : '–') +
        '</td><td>' + fmt(s.volume_removed_mm3, 0) + '</td><td>' + fmt(s.wrong_direction_area_mm2, 1) + '</td>';
      tr.addEventListener('click', () => show_step(i));
      body.appendChild(tr);
    });
    const slider = $('step-slider');
    slider.max = Math.max(0, plan.steps.length - 1);
    slider.addEventListener('input', () => show_step(+slider.value));
    $('show-stock').addEventListener('change', () => show_step(current_step));
    $('show-paths').addEventListener('change', () => show_step(current_step));
    $('show-paths').disabled = data.paths.length === 0;
    $('show-collisions').addEventListener('change', () => show_step(current_step));
  }

  // ---- deviation after verify -------------------------------------------------------------
  let deviation_mesh = null;
  function build_deviation() {
    if (deviation_mesh || !data.deviation) return;
    const g = geometry_of(data.deviation.mesh);
    g.computeVertexNormals();  // smooth shading: the colours vary per vertex
    const values = new Float32Array(bytes_of(data.deviation.values).buffer);
    const v = data.verify || {};
    const dev = v.deviation || {};
    const tol = v.tolerance_mm || 0.1;
    const p95 = Math.max((dev.material_left || {}).p95_mm || 0, (dev.gouge || {}).p95_mm || 0);
    const span = Math.max(4 * tol, p95);
    const colors = new Float32Array(3 * values.length);
    for (let i = 0; i < values.length; ++i) colors.set(deviation_color(values[i], tol, span), 3 * i);
    set_colors(g, colors);
    deviation_mesh = new THREE.Group();
    deviation_mesh.add(new THREE.Mesh(g, flat(0xffffff, { vertexColors: THREE.VertexColors, flatShading: false })), axis_rod());
    deviation_mesh.visible = false;
    scene.add(deviation_mesh);
    // Scale: gouge (left) to material left (right), in mm.
    const stops = [];
    for (let i = 0; i <= 20; ++i) {
      const x = -span + (2 * span * i) / 20;
      stops.push(css(deviation_color(x, tol, span)) + ' ' + (5 * i) + '%');
    }
    $('deviation-bar').style.background = 'linear-gradient(to right,' + stops.join(',') + ')';
    const stat = (o) => 'mean ' + fmt((o || {}).mean_mm, 3) + ', 95% ' + fmt((o || {}).p95_mm, 3) + ', max ' + fmt((o || {}).max_mm, 3) + ' mm';
    const collisions = v.collisions || {};
    let html = '<table><tbody><tr><td>material left</td><td>' + stat(dev.material_left) + '</td></tr><tr><td>gouge</td><td>' +
      stat(dev.gouge) + '</td></tr><tr><td>within ±' + fmt(tol, 2) + ' mm</td><td>' +
      fmt(100 * ((dev.within_tolerance || {}).area_fraction || 0), 1) + '% of the area</td></tr><tr><td>collisions</td><td>' +
      (collisions.count === undefined ? '–' : collisions.count + ' step(s): holder ' + collisions.holder_steps + ', end zones ' +
      collisions.end_zone_steps) + '</td></tr></tbody></table>';
    $('deviation-stats').innerHTML = html;
    for (const line of v.problems || []) {  // verify's own words, as text
      const el = document.createElement('p');
      el.className = 'note';
      el.textContent = line;
      $('deviation-stats').appendChild(el);
    }
    $('deviation-labels').innerHTML = '<span>−' + fmt(span, 2) + ' mm gouge</span><span>±' + fmt(tol, 2) +
      ' mm on target</span><span>+' + fmt(span, 2) + ' mm left</span>';
  }


  // ---- saliency brush (paper 3.3.2) ---------------------------------------------------------
  // Strokes are kept as stamps (centre, radius, paint or erase) in the machine frame, so that the
  // exported field is evaluated at the plan's own model vertices, whatever the display mesh is.
  const stamps = [];
  const brush_points = data.brush ? positions_of(data.brush.points) : null;
  const seg_positions = seg_geometry.getAttribute('position').array;
  const painted = new Float32Array(seg_vertices);
  function stamp_value(value, px, py, pz, s) {
    const dx = px - s.x, dy = py - s.y, dz = pz - s.z, d2 = dx * dx + dy * dy + dz * dz;
    if (d2 >= s.r * s.r) return value;
    const w = 1 - d2 / (s.r * s.r);  // soft edge: 1 at the centre, 0 at the radius
    return s.erase ? Math.min(value, 1 - w) : Math.max(value, w);
  }
  function color_by_paint() {
    const colors = new Float32Array(3 * seg_vertices);
    for (let v = 0; v < seg_vertices; ++v) colors.set(ramp(paint_stops, painted[v]), 3 * v);
    set_colors(seg_geometry, colors);
  }
  function add_stamp(point) {
    const s = { x: point.x, y: point.y, z: point.z, r: +$('brush-radius').value, erase: $('brush-erase').checked };
    stamps.push(s);
    for (let v = 0; v < seg_vertices; ++v)
      painted[v] = stamp_value(painted[v], seg_positions[3 * v], seg_positions[3 * v + 1], seg_positions[3 * v + 2], s);
    color_by_paint();
    render();
    update_brush_status();
  }
  function exported_values() {
    const n = data.brush.points.vertices, out = new Float32Array(n);
    for (const s of stamps)
      for (let v = 0; v < n; ++v)
        out[v] = stamp_value(out[v], brush_points[3 * v], brush_points[3 * v + 1], brush_points[3 * v + 2], s);
    return out;
  }
  // The text format `rotomill plan --saliency FILE` reads (saliency.h): one value per line, per
  // vertex of the input mesh as validated, declared by a "# per-vertex" comment.
  function export_text() {
    const values = exported_values();
    const lines = ['# RotoMill saliency painted in report.html', '# input: ' + plan.input.path,
                   '# per-vertex: ' + values.length + ' values in [0,1], one per vertex of the input mesh'];
    for (const x of values) lines.push(x <= 0 ? '0' : x >= 1 ? '1' : x.toFixed(4));
    return lines.join('\n') + '\n';
  }
  function update_brush_status() {
    let n = 0;
    for (let v = 0; v < seg_vertices; ++v) if (painted[v] > 0) ++n;
    $('brush-status').textContent = stamps.length + ' stamps; ' + n + ' display vertices painted';
  }
  const raycaster = new THREE.Raycaster();
  function hit(event) {
    const r = canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((event.clientX - r.left) / r.width) * 2 - 1, -((event.clientY - r.top) / r.height) * 2 + 1);
    raycaster.setFromCamera(ndc, camera);
    const hits = raycaster.intersectObject(seg_mesh);
    return hits.length ? hits[0].point : null;
  }
  let painting = false;
  canvas.addEventListener('pointerdown', (event) => {
    if (mode !== 'paint' || event.button !== 0) return;
    const p = hit(event);
    if (!p) return;  // off the model: the drag orbits
    painting = true;
    controls.enabled = false;
    add_stamp(p);
  });
  canvas.addEventListener('pointermove', (event) => {
    if (!painting) return;
    const p = hit(event);
    if (p) add_stamp(p);
  });
  window.addEventListener('pointerup', () => {
    painting = false;
    controls.enabled = true;
  });
  function setup_brush() {
    if (!data.brush) {
      $('brush-export').disabled = true;
      $('brush-status').textContent = 'The input mesh was not available when this report was written: no brush.';
      return;
    }
    const size = seg_geometry.boundingSphere.radius;
    $('brush-radius').max = (size / 2).toFixed(1);
    $('brush-radius').value = (size / 12).toFixed(1);
    $('brush-export').addEventListener('click', () => {
      const text = export_text();
      $('saliency-export').value = text;
      const a = document.createElement('a');
      a.href = URL.createObjectURL(new Blob([text], { type: 'text/plain' }));
      a.download = 'saliency.txt';
      document.body.appendChild(a);
      a.click();
      a.remove();
    });
    $('brush-clear').addEventListener('click', () => {
      stamps.length = 0;
      painted.fill(0);
      color_by_paint();
      render();
      update_brush_status();
    });
    update_brush_status();
  }

  // ---- modes --------------------------------------------------------------------------------
  let mode = 'charts';
  const front = new THREE.Vector3(0.15, -1, 0.45);
  function set_mode(m) {
    if (m === 'saliency' && !vertex_saliency) m = 'charts';
    if (m === 'deviation' && !data.deviation) m = 'charts';
    if (m === 'deviation') build_deviation();
    if (m === 'steps' && data.steps.length === 0) m = 'charts';
    if (m === 'steps') build_steps();
    const was = mode;
    mode = m;
    for (const b of document.querySelectorAll('#modes button')) b.classList.toggle('active', b.dataset.mode === m);
    for (const p of document.querySelectorAll('.panel')) p.hidden = p.dataset.mode.split(' ').indexOf(m) < 0;
    charts_group.visible = m === 'charts' || m === 'saliency' || m === 'paint';
    steps_group.visible = m === 'steps';
    if (deviation_mesh) deviation_mesh.visible = m === 'deviation';
    if (m === 'charts') color_by_chart();
    if (m === 'saliency') color_by_saliency();
    if (m === 'paint') color_by_paint();
    const family = (x) => (x === 'charts' || x === 'saliency' || x === 'paint') ? 'model' : x;
    if (family(was) !== family(m) || !framed) {
      framed = true;
      if (m === 'steps') frame(step_objects[0], new THREE.Vector3(0.3, -0.8, 0.9));
      else if (m === 'deviation') frame(deviation_mesh.children[0], front);
      else frame(charts_group.children[0], front);
    }
    if (m === 'steps') show_step(current_step);
    render();
  }
  let framed = false;
  for (const b of document.querySelectorAll('#modes button')) {
    b.addEventListener('click', () => set_mode(b.dataset.mode));
    if ((b.dataset.mode === 'saliency' && !vertex_saliency) || (b.dataset.mode === 'deviation' && !data.deviation) ||
        (b.dataset.mode === 'steps' && data.steps.length === 0) || (b.dataset.mode === 'paint' && !data.brush))
      b.disabled = true;
  }
  for (const [name, dir] of [['view-front', front], ['view-top', new THREE.Vector3(0, 0, 1)],
                             ['view-end', new THREE.Vector3(1, 0, 0)]])
    $(name).addEventListener('click', () => {
      const target = mode === 'steps' ? step_objects[current_step] : mode === 'deviation' ? deviation_mesh.children[0] : charts_group.children[0];
      frame(target, dir);
      render();
    });
  window.addEventListener('resize', () => { resize(); render(); });

  status.marks.model_ms = performance.now();
  build_legend();
  build_step_list();
  setup_brush();
  resize();
  set_mode('charts');
  // The first frame is drawn once the pixels can be read back.
  renderer.getContext().readPixels(0, 0, 1, 1, renderer.getContext().RGBA, renderer.getContext().UNSIGNED_BYTE, new Uint8Array(4));
  status.first_frame_ms = performance.now();
  $('first-frame').textContent = 'first frame drawn ' + status.first_frame_ms.toFixed(0) + ' ms after the page was opened';

  // ---- self-test (tests/report_test.cpp opens the page with #selftest) ---------------------
  function canvas_stats() {
    render();
    const gl = renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight, px = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const bg = [background.r * 255, background.g * 255, background.b * 255];
    let drawn = 0, coloured = 0, hash = 2166136261;
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 24) ++drawn;
      // A coloured pixel, not a grey one: an unlit or failed surface draws black or grey.
      if (Math.max(px[i], px[i + 1], px[i + 2]) - Math.min(px[i], px[i + 1], px[i + 2]) > 40) ++coloured;
      hash = Math.imul(hash ^ px[i] ^ (px[i + 1] << 8) ^ (px[i + 2] << 16), 16777619) >>> 0;
    }
    return { drawn_fraction: drawn / (w * h), coloured_fraction: coloured / (w * h), hash: hash };
  }
  function selftest() {
    const out = { first_frame_ms: status.first_frame_ms, marks: status.marks };
    set_mode('charts');
    out.charts = canvas_stats();
    out.legend = Array.from(document.querySelectorAll('#legend tr[data-chart]')).map((r) => +r.dataset.chart);
    if (data.steps.length > 0) {
      set_mode('steps');
      const slider = $('step-slider');
      const frames = [];
      for (const i of [0, step_objects.length - 1]) {
        slider.value = i;
        slider.dispatchEvent(new Event('input'));
        frames.push({ step: current_step, caption: $('step-caption').textContent, stats: canvas_stats() });
      }
      out.steps = frames;
      // After verify, the holder collisions: their points drawn over the first step with any.
      out.collisions = { objects: collision_objects };
      const first = step_objects.findIndex((g) => g.children.some((o) => o.name === 'collisions'));
      if (first >= 0) {
        slider.value = first;
        slider.dispatchEvent(new Event('input'));
        out.collisions.step = current_step;
        out.collisions.caption = $('step-caption').textContent;
        out.collisions.shown = canvas_stats();
        $('show-collisions').checked = false;
        show_step(current_step);
        out.collisions.hidden = canvas_stats();
        $('show-collisions').checked = true;
      }
    }
    if (vertex_saliency) {
      set_mode('saliency');
      out.saliency = canvas_stats();
    }
    if (data.deviation) {
      set_mode('deviation');
      out.deviation = canvas_stats();
    }
    if (data.brush) {
      set_mode('paint');
      const r = canvas.getBoundingClientRect();
      const at = { clientX: r.left + r.width / 2, clientY: r.top + r.height / 2, button: 0, bubbles: true };
      canvas.dispatchEvent(new PointerEvent('pointerdown', at));
      canvas.dispatchEvent(new PointerEvent('pointermove', Object.assign({}, at, { clientX: at.clientX + 10 })));
      window.dispatchEvent(new PointerEvent('pointerup', at));
      out.stamps = stamps.length;
      $('brush-export').click();
      out.saliency_file = $('saliency-export').value;
    }
    set_mode('charts');
    out.errors = status.errors.slice();
    out.resources = performance.getEntriesByType('resource').map((e) => e.name);
    $('selftest').textContent = JSON.stringify(out);
  }
  if (location.hash === '#selftest') selftest();
  // #steps, #saliency, #deviation, #paint open the page in that mode (links, screenshots).
  else if (['#steps', '#saliency', '#deviation', '#paint'].indexOf(location.hash) >= 0) set_mode(location.hash.slice(1));
})();
