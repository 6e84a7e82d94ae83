/* The page of `wts view`: draws one wts scene or episode in 3D from the JSON embedded in
 * <script id="wts-data">. Runs as a classic script after three.js r147 (global THREE) and
 * THREE.OrbitControls. World frame: metres, z up. Poses are 4x4 row-major; binary arrays are
 * base64 of little-endian typed arrays {dtype, shape, b64}.
 *
 * When everything is drawn, <body> gets data-ready="1" and the counts data-meshes, data-points,
 * data-cuboids, data-voxels, data-robot-poses, data-frames; on failure data-error holds the message. */
(function () {
  'use strict';

  // ---------------------------------------------------------------- colours

  const MESH_COLORS = { target: 0x3fae49, obstacle: 0x505357, structure: 0xc9a47e, table: 0xe6d8b8 };
  // Cloud labels: 0 table, 1 target, 2 obstacle, 3 structure.
  const LABEL_NAMES = ['table', 'target', 'obstacle', 'structure'];
  const LABEL_COLORS = [0x8a6a3a, 0x2fe04a, 0xff8a1f, 0x3d8fe0];
  const UNKNOWN_LABEL_COLOR = 0xff3cf0;
  const CUBOID_COLORS = { table: 0xd9c08c, obstacle: 0xff8a1f, structure: 0x3d8fe0 };
  const VOXEL_COLOR = 0x7fa9d9;
  const HOME_COLOR = 0xb0b4ba;
  const CHOSEN_COLOR = 0x5d80b8;
  const TRACK_COLOR = 0xe3a13b;
  const NULL_P_COLOR = 0xa08cc8;
  const CONTACT_COLOR = 0xff2020;
  const CAMERA_COLORS = [0x35d0e0, 0xe050d0, 0xf0e040, 0x90f060];
  const FRUSTUM_DEPTH = 0.1;

  // ---------------------------------------------------------------- errors

  function reportError(err) {
    const message = (err && err.message) ? err.message : String(err);
    document.body.setAttribute('data-error', message);
    const box = document.getElementById('message');
    if (box) {
      box.textContent = 'wts view: ' + message;
      box.hidden = false;
    }
    console.error('wts view: ' + ((err && err.stack) ? err.stack : message));
  }

  window.addEventListener('error', function (e) { reportError(e.error || e.message); });
  window.addEventListener('unhandledrejection', function (e) { reportError(e.reason); });

  function fail(where, what) {
    throw new Error(where + ': ' + what);
  }

  // ---------------------------------------------------------------- input decoding

  const HOST_LITTLE_ENDIAN = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;
  const DTYPES = {
    f32: { ctor: Float32Array, bytes: 4, getter: 'getFloat32' },
    u32: { ctor: Uint32Array, bytes: 4, getter: 'getUint32' },
    u8: { ctor: Uint8Array, bytes: 1, getter: 'getUint8' },
  };

  function isObject(v) {
    return v !== null && typeof v === 'object' && !Array.isArray(v);
  }

  // Decodes {dtype, shape, b64}, checking the dtype and the shape (null: any length for that dimension).
  function decodeArray(obj, where, dtype, shape) {
    if (!isObject(obj) || typeof obj.b64 !== 'string' || !Array.isArray(obj.shape)) {
      fail(where, 'expected an array object {"dtype", "shape", "b64"}');
    }
    if (obj.dtype !== dtype) fail(where, 'dtype ' + JSON.stringify(obj.dtype) + ', expected "' + dtype + '"');
    if (obj.shape.length !== shape.length) {
      fail(where, 'shape [' + obj.shape.join(',') + '] has ' + obj.shape.length + ' dimensions, expected ' + shape.length);
    }
    let count = 1;
    obj.shape.forEach(function (n, i) {
      if (!Number.isInteger(n) || n < 0) fail(where, 'shape [' + obj.shape.join(',') + '] is not a list of counts');
      if (shape[i] !== null && n !== shape[i]) {
        fail(where, 'shape [' + obj.shape.join(',') + '], dimension ' + i + ' should be ' + shape[i]);
      }
      count *= n;
    });
    const type = DTYPES[dtype];
    let binary;
    try {
      binary = atob(obj.b64);
    } catch (e) {
      fail(where, 'invalid base64');
    }
    if (binary.length !== count * type.bytes) {
      fail(where, binary.length + ' bytes for shape [' + obj.shape.join(',') + '] of ' + dtype + ' (expected ' +
           count * type.bytes + ')');
    }
    const bytes = new Uint8Array(binary.length);
    for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
    let data;
    if (type.bytes === 1 || HOST_LITTLE_ENDIAN) {
      data = new type.ctor(bytes.buffer);
    } else {
      data = new type.ctor(count);
      const view = new DataView(bytes.buffer);
      for (let i = 0; i < count; ++i) data[i] = view[type.getter](i * type.bytes, true);
    }
    return { data: data, shape: obj.shape.slice() };
  }

  function checkFinite(arr, where) {
    for (let i = 0; i < arr.length; ++i) {
      if (!Number.isFinite(arr[i])) fail(where, 'non-finite value at index ' + i);
    }
  }

  function numberArray(v, n, where) {
    if (!Array.isArray(v) || v.length !== n || !v.every(Number.isFinite)) fail(where, 'expected ' + n + ' numbers');
    return v;
  }

  function finiteNumber(v, where) {
    if (!Number.isFinite(v)) fail(where, 'expected a number, got ' + JSON.stringify(v));
    return v;
  }

  // Writes the row-major 4x4 at a[offset..offset+16) into the (column-major) THREE.Matrix4 m.
  function setRowMajor(m, a, offset) {
    const e = m.elements;
    for (let r = 0; r < 4; ++r) {
      for (let c = 0; c < 4; ++c) e[c * 4 + r] = a[offset + r * 4 + c];
    }
    return m;
  }

  function poseMatrix(v, where) {
    return setRowMajor(new THREE.Matrix4(), numberArray(v, 16, where), 0);
  }

  function readData() {
    const node = document.getElementById('wts-data');
    if (!node) fail('page', 'no <script id="wts-data"> element');
    let data;
    try {
      data = JSON.parse(node.textContent);
    } catch (e) {
      fail('wts-data', 'invalid JSON (' + e.message + ')');
    }
    if (typeof data === 'string') fail('wts-data', 'the data placeholder was not filled in');
    if (!isObject(data)) fail('wts-data', 'expected a JSON object');
    if (data.version !== 1) fail('wts-data.version', JSON.stringify(data.version) + ', expected 1');
    return data;
  }

  // ---------------------------------------------------------------- small DOM helpers

  function el(tag, attrs, children) {
    const node = document.createElement(tag);
    if (attrs) {
      Object.keys(attrs).forEach(function (k) {
        if (k === 'text') node.textContent = attrs[k];
        else if (k === 'className') node.className = attrs[k];
        else node.setAttribute(k, attrs[k]);
      });
    }
    (children || []).forEach(function (c) { if (c) node.appendChild(c); });
    return node;
  }

  function swatch(color) {
    const s = el('span', { className: 'swatch' });
    s.style.background = '#' + new THREE.Color(color).getHexString();
    return s;
  }

  function formatValue(v) {
    if (v === null || v === undefined) return '\u2014';
    if (typeof v === 'number') return Number.isInteger(v) ? String(v) : String(Number(v.toPrecision(6)));
    if (Array.isArray(v)) return v.map(formatValue).join(', ');
    return String(v);
  }

  function keyValueTable(obj) {
    const table = el('table', { className: 'kv' });
    Object.keys(obj).forEach(function (k) {
      const v = obj[k];
      const cell = el('td', { className: typeof v === 'number' ? 'num' : '' });
      if (isObject(v)) cell.appendChild(keyValueTable(v));
      else cell.textContent = formatValue(v);
      table.appendChild(el('tr', null, [el('td', { className: 'k', text: k }), cell]));
    });
    return table;
  }

  // ---------------------------------------------------------------- layers

  function makeLayers(scene, requestRender) {
    const container = document.getElementById('layers');
    const layers = {};

    // A checkbox row toggling `object`'s visibility; returns the row so callers can append legends.
    function toggleRow(parent, label, object, visible, color, count) {
      const box = el('input', { type: 'checkbox' });
      box.checked = visible;
      object.visible = visible;
      box.addEventListener('change', function () {
        object.visible = box.checked;
        requestRender();
      });
      const row = el('label', { className: 'layer' }, [box, color !== null ? swatch(color) : null,
        el('span', { text: label }), count !== undefined ? el('span', { className: 'count', text: String(count) }) : null]);
      parent.appendChild(row);
      row.checkbox = box;
      return row;
    }

    return {
      add: function (key, label, visible, color, count) {
        const group = new THREE.Group();
        group.name = key;
        scene.add(group);
        const row = toggleRow(container, label, group, visible, color, count);
        layers[key] = { group: group, row: row };
        return layers[key];
      },
      // A nested checkbox (e.g. one robot pose) inside a <details> list under a layer.
      addSub: function (details, label, object, color) {
        return toggleRow(details, label, object, true, color);
      },
      get: function (key) { return layers[key] || null; },
      setVisible: function (key, visible) {
        const layer = layers[key];
        if (!layer) return;
        layer.row.checkbox.checked = visible;
        layer.group.visible = visible;
        requestRender();
      },
      container: container,
    };
  }

  function legend(entries) {
    return el('div', { className: 'legend' }, entries.map(function (e) {
      return el('span', null, [swatch(e[1]), el('span', { text: e[0] })]);
    }));
  }

  // ---------------------------------------------------------------- scene meshes

  function buildMeshes(data, layer) {
    const meshes = data.meshes || [];
    if (!Array.isArray(meshes)) fail('meshes', 'expected a list');
    const byName = {};
    let table = null;
    const materials = {};
    Object.keys(MESH_COLORS).forEach(function (role) {
      materials[role] = new THREE.MeshLambertMaterial({
        color: MESH_COLORS[role], flatShading: true, side: THREE.DoubleSide,
        // Pushed back in depth so cloud points, cuboid edges and the grid lying on a surface stay visible.
        polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
      });
    });
    meshes.forEach(function (m, i) {
      const where = 'meshes[' + i + ']';
      if (!isObject(m)) fail(where, 'expected an object');
      if (!materials[m.role]) fail(where + '.role', JSON.stringify(m.role) + ' is not target/obstacle/structure/table');
      const v = decodeArray(m.vertices, where + '.vertices', 'f32', [null, 3]);
      const f = decodeArray(m.faces, where + '.faces', 'u32', [null, 3]);
      checkFinite(v.data, where + '.vertices');
      const n = v.shape[0];
      for (let k = 0; k < f.data.length; ++k) {
        if (f.data[k] >= n) fail(where + '.faces', 'index ' + f.data[k] + ' >= ' + n + ' vertices');
      }
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.BufferAttribute(v.data, 3));
      geometry.setIndex(new THREE.BufferAttribute(f.data, 1));
      geometry.computeVertexNormals();
      const mesh = new THREE.Mesh(geometry, materials[m.role]);
      mesh.name = String(m.name);
      layer.group.add(mesh);
      byName[mesh.name] = mesh;
      if (m.role === 'table' && !table) table = mesh;
    });
    return { count: meshes.length, byName: byName, table: table };
  }

  // ---------------------------------------------------------------- segmented cloud

  function buildCloud(cloud, layer) {
    const p = decodeArray(cloud.positions, 'cloud.positions', 'f32', [null, 3]);
    const n = p.shape[0];
    const labels = decodeArray(cloud.labels, 'cloud.labels', 'u8', [n]);
    const palette = LABEL_COLORS.map(function (c) { return new THREE.Color(c); });
    const unknown = new THREE.Color(UNKNOWN_LABEL_COLOR);
    const colors = new Float32Array(n * 3);
    for (let i = 0; i < n; ++i) {
      const c = palette[labels.data[i]] || unknown;
      colors[3 * i] = c.r;
      colors[3 * i + 1] = c.g;
      colors[3 * i + 2] = c.b;
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(p.data, 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    const material = new THREE.PointsMaterial({ size: 0.006, sizeAttenuation: true, vertexColors: true });
    layer.group.add(new THREE.Points(geometry, material));
    return n;
  }

  // ---------------------------------------------------------------- cuboids

  function buildCuboids(cuboids, layer) {
    if (!Array.isArray(cuboids)) fail('cuboids', 'expected a list');
    const solid = {};
    const dashed = {};
    Object.keys(CUBOID_COLORS).forEach(function (label) {
      solid[label] = new THREE.LineBasicMaterial({ color: CUBOID_COLORS[label] });
      dashed[label] = new THREE.LineDashedMaterial({
        color: CUBOID_COLORS[label], dashSize: 0.015, gapSize: 0.012, transparent: true, opacity: 0.7,
      });
    });
    cuboids.forEach(function (c, i) {
      const where = 'cuboids[' + i + ']';
      if (!isObject(c)) fail(where, 'expected an object');
      if (!solid[c.label]) fail(where + '.label', JSON.stringify(c.label) + ' is not table/obstacle/structure');
      const h = numberArray(c.half_extents, 3, where + '.half_extents');
      const box = new THREE.BoxGeometry(2 * h[0], 2 * h[1], 2 * h[2]);
      const edges = new THREE.EdgesGeometry(box);
      box.dispose();
      const lines = new THREE.LineSegments(edges, c.unseen ? dashed[c.label] : solid[c.label]);
      if (c.unseen) lines.computeLineDistances();
      lines.matrixAutoUpdate = false;
      lines.matrix.copy(poseMatrix(c.pose, where + '.pose'));
      lines.name = 'cuboid ' + i + ' (' + c.label + ', segment ' + c.segment + (c.unseen ? ', unseen' : '') + ')';
      layer.group.add(lines);
    });
    return cuboids.length;
  }

  // ---------------------------------------------------------------- occupancy voxels

  function buildVoxels(voxels, layer) {
    if (!isObject(voxels)) fail('voxels', 'expected an object');
    const size = finiteNumber(voxels.size, 'voxels.size');
    if (size <= 0) fail('voxels.size', 'must be positive');
    const c = decodeArray(voxels.centers, 'voxels.centers', 'f32', [null, 3]);
    checkFinite(c.data, 'voxels.centers');
    const n = c.shape[0];
    if (n === 0) return 0;
    const geometry = new THREE.BoxGeometry(size * 0.92, size * 0.92, size * 0.92);
    const material = new THREE.MeshLambertMaterial({ color: VOXEL_COLOR });
    const mesh = new THREE.InstancedMesh(geometry, material, n);
    const m = new THREE.Matrix4();
    for (let i = 0; i < n; ++i) {
      m.makeTranslation(c.data[3 * i], c.data[3 * i + 1], c.data[3 * i + 2]);
      mesh.setMatrixAt(i, m);
    }
    mesh.instanceMatrix.needsUpdate = true;
    mesh.frustumCulled = false;  // the cube geometry's bounds are not the instances' bounds
    layer.group.add(mesh);
    return n;
  }

  // ---------------------------------------------------------------- robot

  // One geometry per link shape, shared by every drawn configuration. Cylinders and capsules are
  // along the shape frame's z axis; three.js builds them along y, so they are turned about x.
  function shapeGeometry(s, where) {
    if (!isObject(s)) fail(where, 'expected an object');
    const size = numberArray(s.size, 3, where + '.size');
    if (size.some(function (x) { return x < 0; })) fail(where + '.size', 'negative size');
    let g;
    switch (s.type) {
      case 'sphere':
        return new THREE.SphereGeometry(size[0], 20, 12);
      case 'cylinder':
        g = new THREE.CylinderGeometry(size[0], size[0], size[1], 20);
        g.rotateX(Math.PI / 2);
        return g;
      case 'capsule':
        g = new THREE.CapsuleGeometry(size[0], size[1], 6, 20);
        g.rotateX(Math.PI / 2);
        return g;
      case 'box':
        return new THREE.BoxGeometry(size[0], size[1], size[2]);
      case 'convex': {  // a mesh collision's hull: triangles in the shape frame
        const v = decodeArray(s.vertices, where + '.vertices', 'f32', [null, 3]);
        const f = decodeArray(s.faces, where + '.faces', 'u32', [null, 3]);
        checkFinite(v.data, where + '.vertices');
        for (let k = 0; k < f.data.length; ++k) {
          if (f.data[k] >= v.shape[0]) fail(where + '.faces', 'index ' + f.data[k] + ' >= ' + v.shape[0] + ' vertices');
        }
        g = new THREE.BufferGeometry();
        g.setAttribute('position', new THREE.BufferAttribute(v.data, 3));
        g.setIndex(new THREE.BufferAttribute(f.data, 1));
        g.computeVertexNormals();
        return g;
      }
      default:
        return fail(where + '.type', JSON.stringify(s.type) + ' is not sphere/cylinder/capsule/box/convex');
    }
  }

  function robotModel(robot) {
    if (!Array.isArray(robot.links)) fail('robot.links', 'expected a list');
    return robot.links.map(function (link, i) {
      const where = 'robot.links[' + i + ']';
      if (!isObject(link) || !Array.isArray(link.shapes)) fail(where, 'expected {"name", "shapes": [..]}');
      return {
        name: String(link.name),
        shapes: link.shapes.map(function (s, k) {
          const sw = where + '.shapes[' + k + ']';
          return { geometry: shapeGeometry(s, sw), X_LS: poseMatrix(s.X_LS, sw + '.X_LS') };
        }),
      };
    });
  }

  // One drawn robot: a group per link (matrix X_WL) holding a mesh per shape (matrix X_LS).
  function robotInstance(model, material) {
    const group = new THREE.Group();
    const links = model.map(function (link) {
      const lg = new THREE.Group();
      lg.name = link.name;
      lg.matrixAutoUpdate = false;
      const meshes = link.shapes.map(function (s) {
        const mesh = new THREE.Mesh(s.geometry, material);
        mesh.matrixAutoUpdate = false;
        mesh.matrix.copy(s.X_LS);
        lg.add(mesh);
        return mesh;
      });
      group.add(lg);
      return { name: link.name, group: lg, meshes: meshes };
    });
    return { group: group, links: links };
  }

  function setLinkPoses(instance, poses, offset) {
    instance.links.forEach(function (link, i) {
      setRowMajor(link.group.matrix, poses, offset + 16 * i);
      link.group.matrixWorldNeedsUpdate = true;
    });
  }

  // Translucent, and pushed back in depth so a solid robot sharing a link pose (the base) shows cleanly.
  function ghostMaterial(color, opacity) {
    return new THREE.MeshLambertMaterial({
      color: color, transparent: true, opacity: opacity, depthWrite: false,
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 4,
    });
  }

  function poseMaterial(pose, where) {
    if (pose.kind === 'home') return ghostMaterial(HOME_COLOR, 0.16);
    if (pose.kind === 'chosen') return new THREE.MeshLambertMaterial({ color: CHOSEN_COLOR });
    if (pose.kind === 'candidate') {
      if (pose.p === null || pose.p === undefined) return ghostMaterial(NULL_P_COLOR, 0.25);
      const p = Math.min(1, Math.max(0, finiteNumber(pose.p, where + '.p')));
      return ghostMaterial(new THREE.Color().setHSL(p / 3, 0.9, 0.5), 0.28);
    }
    return fail(where + '.kind', JSON.stringify(pose.kind) + ' is not home/chosen/candidate');
  }

  function poseDetails(layer, title) {
    const details = el('details', null, [el('summary', { text: title })]);
    layer.row.after(details);
    return details;
  }

  function buildRobotPoses(robot, model, layers, layersApi) {
    const poses = robot.poses || [];
    if (!Array.isArray(poses)) fail('robot.poses', 'expected a list');
    const instances = [];
    const details = {};
    poses.forEach(function (pose, i) {
      const where = 'robot.poses[' + i + ']';
      if (!isObject(pose)) fail(where, 'expected an object');
      const material = poseMaterial(pose, where);
      const lp = decodeArray(pose.link_poses, where + '.link_poses', 'f32', [model.length, 16]);
      checkFinite(lp.data, where + '.link_poses');
      const inst = robotInstance(model, material);
      inst.group.name = String(pose.name);
      setLinkPoses(inst, lp.data, 0);
      const layer = layers[pose.kind];
      layer.group.add(inst.group);
      if (!details[pose.kind]) details[pose.kind] = poseDetails(layer, 'each pose');
      const label = String(pose.name) + (pose.p !== null && pose.p !== undefined ? '  (p ' + formatValue(pose.p) + ')' : '');
      layersApi.addSub(details[pose.kind], label, inst.group, material.color);
      instances.push({ kind: pose.kind, instance: inst, linkPoses: lp.data });
    });
    return instances;
  }

  // The tracks, concatenated in order, drawn as one extra robot following the time slider.
  function buildTrack(robot, model, layer) {
    const tracks = robot.tracks || [];
    if (!Array.isArray(tracks)) fail('robot.tracks', 'expected a list');
    const parts = tracks.map(function (t, i) {
      const where = 'robot.tracks[' + i + ']';
      if (!isObject(t)) fail(where, 'expected an object');
      const lp = decodeArray(t.link_poses, where + '.link_poses', 'f32', [null, model.length, 16]);
      checkFinite(lp.data, where + '.link_poses');
      return { name: String(t.name), frames: lp.shape[0], data: lp.data };
    });
    const frames = parts.reduce(function (sum, p) { return sum + p.frames; }, 0);
    if (frames === 0) return null;
    // Drawn in front where it coincides with a static pose (a shared base link, the chosen start).
    const material = new THREE.MeshLambertMaterial({
      color: TRACK_COLOR, polygonOffset: true, polygonOffsetFactor: -1, polygonOffsetUnits: -4,
    });
    const inst = robotInstance(model, material);
    inst.group.name = 'track';
    layer.group.add(inst.group);
    const frameSize = model.length * 16;
    return {
      instance: inst,
      frames: frames,
      // Shows global frame f; returns "name k/n" of the track it falls in.
      show: function (f) {
        let local = f;
        for (let i = 0; i < parts.length; ++i) {
          if (local < parts[i].frames) {
            setLinkPoses(inst, parts[i].data, local * frameSize);
            return parts[i].name + ' ' + (local + 1) + '/' + parts[i].frames;
          }
          local -= parts[i].frames;
        }
        return '';
      },
    };
  }

  // ---------------------------------------------------------------- contact

  function textSprite(text) {
    const canvas = document.createElement('canvas');
    const ctx = canvas.getContext('2d');
    const font = '600 34px system-ui, sans-serif';
    ctx.font = font;
    const w = Math.ceil(ctx.measureText(text).width) + 28;
    const h = 52;
    canvas.width = w;
    canvas.height = h;
    ctx.font = font;
    ctx.fillStyle = 'rgba(150, 10, 10, 0.92)';
    ctx.fillRect(0, 0, w, h);
    ctx.fillStyle = '#ffffff';
    ctx.textBaseline = 'middle';
    ctx.fillText(text, 14, h / 2 + 1);
    const texture = new THREE.CanvasTexture(canvas);
    texture.minFilter = THREE.LinearFilter;
    texture.generateMipmaps = false;
    const material = new THREE.SpriteMaterial({ map: texture, depthTest: false, depthWrite: false, sizeAttenuation: false });
    const sprite = new THREE.Sprite(material);
    const height = 0.035;
    sprite.scale.set(height * w / h, height, 1);
    sprite.center.set(0.5, -0.6);
    sprite.renderOrder = 10;
    return sprite;
  }

  function findLink(instance, name) {
    return instance.links.find(function (l) { return l.name === name; }) || null;
  }

  function visibleInScene(object) {
    for (let o = object; o; o = o.parent) if (!o.visible) return false;
    return true;
  }

  // Marks the contact link red on the animated robot and the chosen ones (`owners`, in that order)
  // and the touched scene mesh; the label sits on the first owner shown. Returns the function that
  // places the label and applies the layer's on/off to the red marking, called before every render
  // since the link moves with the time slider.
  function buildContact(contact, owners, meshesByName, layer) {
    if (!isObject(contact)) fail('contact', 'expected an object or null');
    const linkName = String(contact.link);
    const objectName = String(contact.object);
    const material = new THREE.MeshLambertMaterial({
      color: CONTACT_COLOR, emissive: 0x600000, side: THREE.DoubleSide,
      polygonOffset: true, polygonOffsetFactor: -1, polygonOffsetUnits: -4,
    });
    const links = [];
    const marked = [];  // every mesh drawn red while the layer is on
    owners.forEach(function (owner) {
      const link = findLink(owner, linkName);
      if (link) { links.push(link); marked.push.apply(marked, link.meshes); }
      const other = contact.self ? findLink(owner, objectName) : null;
      if (other) marked.push.apply(marked, other.meshes);
    });
    const mesh = meshesByName[objectName] || null;
    if (mesh) marked.push(mesh);
    const originals = marked.map(function (m) { return m.material; });
    let markedOn = null;
    const sprite = textSprite('contact: ' + linkName + ' \u2013 ' + objectName + (contact.self ? ' (self)' : ''));
    layer.group.add(sprite);
    const box = new THREE.Box3();
    return function place() {
      if (markedOn !== layer.group.visible) {
        markedOn = layer.group.visible;
        marked.forEach(function (m, i) { m.material = markedOn ? material : originals[i]; });
      }
      const link = links.find(function (l) { return visibleInScene(l.group); });
      const anchor = link ? link.group : (links.length ? links[0].group : mesh);
      if (anchor) box.setFromObject(anchor);
      else box.makeEmpty();
      if (box.isEmpty()) {
        sprite.position.set(0, 0, 0.3);
      } else {
        box.getCenter(sprite.position);
        sprite.position.z = box.max.z;
      }
    };
  }

  // ---------------------------------------------------------------- cameras

  function buildCameras(cameras, layer) {
    if (!Array.isArray(cameras)) fail('cameras', 'expected a list');
    const container = document.getElementById('cameras');
    cameras.forEach(function (cam, i) {
      const where = 'cameras[' + i + ']';
      if (!isObject(cam)) fail(where, 'expected an object');
      const X = poseMatrix(cam.pose, where + '.pose');
      const k = {};
      ['fx', 'fy', 'cx', 'cy', 'width', 'height'].forEach(function (f) { k[f] = finiteNumber(cam[f], where + '.' + f); });
      if (k.fx <= 0 || k.fy <= 0) fail(where, 'focal lengths must be positive');
      const d = FRUSTUM_DEPTH;
      const corner = function (u, v) {
        return new THREE.Vector3((u - k.cx) / k.fx * d, (v - k.cy) / k.fy * d, d).applyMatrix4(X);
      };
      const o = new THREE.Vector3().applyMatrix4(X);
      const c = [corner(0, 0), corner(k.width, 0), corner(k.width, k.height), corner(0, k.height)];
      // A small tick above the image's top edge (v = 0) shows which way is up in the image.
      const top = corner(k.width / 2, -0.12 * k.height);
      const pts = [o, c[0], o, c[1], o, c[2], o, c[3], c[0], c[1], c[1], c[2], c[2], c[3], c[3], c[0],
                   c[0], top, top, c[1]];
      const geometry = new THREE.BufferGeometry().setFromPoints(pts);
      const color = CAMERA_COLORS[i % CAMERA_COLORS.length];
      const lines = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: color }));
      lines.name = String(cam.name);
      layer.group.add(lines);
      container.appendChild(cameraPanel(cam, k, color, where));
    });
    document.getElementById('cameras-section').hidden = cameras.length === 0;
  }

  function cameraPanel(cam, k, color, where) {
    const title = el('div', { className: 'layer' }, [swatch(color), el('strong', { text: String(cam.name) })]);
    const meta = el('div', {
      className: 'meta',
      text: k.width + '\u00d7' + k.height + ' px, fx ' + formatValue(k.fx) + ', fy ' + formatValue(k.fy),
    });
    const box = el('div', { className: 'camera' }, [title, meta]);
    const images = cam.images || [];
    if (!Array.isArray(images)) fail(where + '.images', 'expected a list');
    images.forEach(function (im, j) {
      if (!isObject(im) || typeof im.png_b64 !== 'string') fail(where + '.images[' + j + ']', 'expected {"name", "png_b64"}');
      const img = el('img', { alt: String(im.name), src: 'data:image/png;base64,' + im.png_b64 });
      box.appendChild(el('figure', null, [img, el('figcaption', { text: String(im.name) })]));
    });
    return box;
  }

  // ---------------------------------------------------------------- panel

  function buildPanel(data, counts) {
    if (data.title !== undefined) {
      document.getElementById('title').textContent = String(data.title);
      document.title = String(data.title);
    }
    const info = document.getElementById('info');
    const panel = data.panel || {};
    if (!isObject(panel)) fail('panel', 'expected an object');
    const rows = Object.assign({}, panel);
    if (data.contact) {
      rows.contact = String(data.contact.link) + ' \u2013 ' + String(data.contact.object) + (data.contact.self ? ' (self)' : '');
    }
    rows.drawn = counts.meshes + ' meshes, ' + counts.points + ' points, ' + counts.cuboids + ' cuboids, ' +
      counts.voxels + ' voxels, ' + counts.poses + ' poses, ' + counts.frames + ' frames';
    info.appendChild(keyValueTable(rows));
  }

  // ---------------------------------------------------------------- view

  function makeRenderer() {
    const canvas = document.getElementById('view');
    const renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: false, powerPreference: 'low-power' });
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.setSize(window.innerWidth, window.innerHeight, false);
    renderer.setClearColor(0x1d2024, 1);
    return renderer;
  }

  function addEnvironment(scene, layersApi) {
    const sky = new THREE.HemisphereLight(0xf4f6ff, 0x3a3530, 0.6);
    sky.position.set(0, 0, 1);  // the hemisphere's "up" is its position direction
    scene.add(sky);
    const sun = new THREE.DirectionalLight(0xffffff, 0.6);
    sun.position.set(1.5, -1.0, 3.0);
    scene.add(sun);
    const fill = new THREE.DirectionalLight(0xffffff, 0.2);
    fill.position.set(-2.0, 1.5, 1.0);
    scene.add(fill);
    const grid = layersApi.add('grid', 'Grid (z = 0, 10 cm)', true, null);
    const helper = new THREE.GridHelper(4, 40, 0x5a616b, 0x3a4048);
    helper.rotation.x = Math.PI / 2;  // GridHelper lies in x-y of a y-up world; turn it onto z = 0.
    grid.group.add(helper);
    grid.group.add(new THREE.AxesHelper(0.2));
  }

  // Looks at the table (else the scene) from the robot's side, a little above.
  function initialView(camera, controls, focus, robotBase) {
    const box = focus.table ? new THREE.Box3().setFromObject(focus.table) : focus.all.clone();
    const all = focus.all;
    const target = new THREE.Vector3();
    if (box.isEmpty()) target.set(0, 0, 0);
    else box.getCenter(target).setZ(box.max.z);
    let radius = 0.8;
    if (!all.isEmpty()) radius = Math.max(0.3, all.getBoundingSphere(new THREE.Sphere()).radius);
    const dir = new THREE.Vector3(-1, 0, 0);
    if (robotBase) {
      const d = robotBase.clone().sub(target).setZ(0);
      if (d.lengthSq() > 1e-6) dir.copy(d.normalize());
    }
    // From the side (about 70 degrees off the robot-table axis), looking at the point between the robot's
    // base and the table, so that neither the base nor the structures hide the target, the arm and the table.
    dir.applyAxisAngle(new THREE.Vector3(0, 0, 1), -1.25);
    if (robotBase) target.set(0.5 * (target.x + robotBase.x), 0.5 * (target.y + robotBase.y), target.z);
    camera.position.copy(target).addScaledVector(dir, 1.7 * radius).add(new THREE.Vector3(0, 0, 1.5 * radius));
    controls.target.copy(target);
    camera.near = Math.max(0.005, radius / 200);
    camera.far = radius * 50;
    camera.updateProjectionMatrix();
    controls.update();
  }

  // ---------------------------------------------------------------- time slider

  function makeTimebar(track, requestRender) {
    const bar = document.getElementById('timebar');
    const slider = document.getElementById('frame');
    const label = document.getElementById('frame-label');
    const play = document.getElementById('play');
    const speed = document.getElementById('speed');
    let playing = false;
    let position = 0;
    let last = null;
    const show = function (f) {
      const name = track.show(f);
      slider.value = String(f);
      label.textContent = 'frame ' + (f + 1) + '/' + track.frames + ' \u00b7 ' + name;
      requestRender();
    };
    const setPlaying = function (on) {
      playing = on;
      last = null;
      play.innerHTML = on ? '&#10074;&#10074;' : '&#9654;';
      if (on && Number(slider.value) >= track.frames - 1) { position = 0; show(0); }
      requestRender();
    };
    slider.max = String(track.frames - 1);
    bar.hidden = false;
    slider.addEventListener('input', function () { position = Number(slider.value); show(position); });
    play.addEventListener('click', function () { setPlaying(!playing); });
    window.addEventListener('keydown', function (e) {
      if (e.target && (e.target.tagName === 'INPUT' && e.target.type !== 'checkbox' && e.target.type !== 'range')) return;
      if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
      else if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
        e.preventDefault();
        setPlaying(false);
        position = Math.min(track.frames - 1, Math.max(0, Math.round(position) + (e.key === 'ArrowRight' ? 1 : -1)));
        show(position);
      }
    });
    show(0);
    return {
      seek: function (f) {
        position = Math.min(track.frames - 1, Math.max(0, Math.round(f)));
        show(position);
      },
      // Advances playback to time t (ms); returns whether another frame is wanted.
      tick: function (t) {
        if (!playing) return false;
        if (last !== null) position += (t - last) / 1000 * Number(speed.value);
        last = t;
        if (position >= track.frames - 1) {
          position = track.frames - 1;
          show(position);
          setPlaying(false);
          return false;
        }
        const f = Math.floor(position);
        if (String(f) !== slider.value) show(f);
        return true;
      },
    };
  }

  // The page address may carry view options after '#', e.g. "#show=voxels&hide=cloud,meshes&frame=5"
  // (layer keys: meshes, cloud, cuboids, voxels, robot-chosen, robot-candidates, robot-home, track,
  // contact, cameras, grid; panel=0 hides the side panel).
  function applyHashOptions(layersApi, timebar) {
    const params = new URLSearchParams(window.location.hash.replace(/^#/, ''));
    const keys = function (name) { return (params.get(name) || '').split(',').filter(Boolean); };
    keys('show').forEach(function (k) { layersApi.setVisible(k, true); });
    keys('hide').forEach(function (k) { layersApi.setVisible(k, false); });
    const frame = Number(params.get('frame'));
    if (timebar && params.has('frame') && Number.isFinite(frame)) timebar.seek(frame);
    if (params.get('panel') === '0') document.body.classList.add('panel-hidden');
  }

  // ---------------------------------------------------------------- main

  // The renderer, scene, camera and orbit controls; draws on demand (one frame per request).
  // `beforeRender` hooks run before each frame (playback, the contact label).
  function makeView() {
    const renderer = makeRenderer();
    const scene = new THREE.Scene();
    const camera = new THREE.PerspectiveCamera(45, window.innerWidth / Math.max(1, window.innerHeight), 0.01, 100);
    camera.up.set(0, 0, 1);  // before the controls, which orbit about camera.up
    const controls = new THREE.OrbitControls(camera, renderer.domElement);
    const view = { renderer: renderer, scene: scene, camera: camera, controls: controls, beforeRender: [] };
    let pending = false;
    view.draw = function (t) {
      pending = false;
      view.beforeRender.forEach(function (hook) { hook(t); });
      renderer.render(scene, camera);
    };
    view.requestRender = function () {
      if (!pending) { pending = true; requestAnimationFrame(view.draw); }
    };
    controls.addEventListener('change', view.requestRender);
    window.addEventListener('resize', function () {
      camera.aspect = window.innerWidth / Math.max(1, window.innerHeight);
      camera.updateProjectionMatrix();
      renderer.setSize(window.innerWidth, window.innerHeight, false);
      view.requestRender();
    });
    return view;
  }

  function countBadge(layer, text) {
    layer.row.appendChild(el('span', { className: 'count', text: String(text) }));
  }

  // Meshes, cloud, cuboids and voxels; fills their counts and returns the meshes' {byName, table}.
  function addSceneLayers(data, layersApi, counts) {
    const meshLayer = layersApi.add('meshes', 'Scene meshes', true, null, (data.meshes || []).length);
    layersApi.container.appendChild(legend(Object.keys(MESH_COLORS).map(function (r) { return [r, MESH_COLORS[r]]; })));
    const meshes = buildMeshes(data, meshLayer);
    counts.meshes = meshes.count;
    if (data.cloud) {
      const layer = layersApi.add('cloud', 'Segmented cloud', true, null);
      layersApi.container.appendChild(legend(LABEL_NAMES.map(function (n, i) { return [n, LABEL_COLORS[i]]; })));
      counts.points = buildCloud(data.cloud, layer);
      countBadge(layer, counts.points);
    }
    if (data.cuboids) {
      const layer = layersApi.add('cuboids', 'Cuboids (dashed: unseen)', true, null, data.cuboids.length);
      counts.cuboids = buildCuboids(data.cuboids, layer);
    }
    if (data.voxels) {
      const layer = layersApi.add('voxels', 'Occupancy voxels', false, VOXEL_COLOR);
      counts.voxels = buildVoxels(data.voxels, layer);
      countBadge(layer, counts.voxels);
    }
    return meshes;
  }

  // Static poses and the track; returns {track, owners (robots that show the contact), base}.
  function addRobotLayers(robot, layersApi, counts) {
    if (!isObject(robot)) fail('robot', 'expected an object');
    const model = robotModel(robot);
    const poseLayers = {
      chosen: layersApi.add('robot-chosen', 'Robot: chosen', true, CHOSEN_COLOR),
      candidate: layersApi.add('robot-candidates', 'Robot: candidates', true, null),
      home: layersApi.add('robot-home', 'Robot: home', true, HOME_COLOR),
    };
    poseLayers.candidate.row.after(legend([0, 0.25, 0.5, 0.75, 1].map(function (p) {
      return ['p ' + p, new THREE.Color().setHSL(p / 3, 0.9, 0.5)];
    })));
    const instances = buildRobotPoses(robot, model, poseLayers, layersApi);
    counts.poses = instances.length;
    Object.keys(poseLayers).forEach(function (kind) {
      countBadge(poseLayers[kind], instances.filter(function (p) { return p.kind === kind; }).length);
    });
    const trackLayer = layersApi.add('track', 'Robot: track animation', true, TRACK_COLOR);
    const track = buildTrack(robot, model, trackLayer);
    counts.frames = track ? track.frames : 0;
    countBadge(trackLayer, counts.frames + ' frames');
    const owners = track ? [track.instance] : [];
    instances.forEach(function (p) { if (p.kind === 'chosen') owners.push(p.instance); });
    let base = null;
    if (model.length && instances.length) {
      const first = instances[0].linkPoses;
      base = new THREE.Vector3(first[3], first[7], first[11]);
    } else if (model.length && track) {
      track.show(0);
      base = new THREE.Vector3().setFromMatrixPosition(track.instance.links[0].group.matrix);
    }
    return { track: track, owners: owners, base: base };
  }

  function installViewKeys(view, focus, robotBase) {
    const resetView = function () {
      initialView(view.camera, view.controls, focus, robotBase);
      view.requestRender();
    };
    resetView();
    window.addEventListener('keydown', function (e) { if (e.key === 'r' || e.key === 'R') resetView(); });
    document.getElementById('panel-toggle').addEventListener('click', function () {
      document.body.classList.toggle('panel-hidden');
    });
  }

  function sceneBounds(scene, layersApi) {
    scene.updateMatrixWorld(true);
    const all = new THREE.Box3();
    ['meshes', 'cloud', 'robot-chosen', 'robot-home', 'track'].forEach(function (key) {
      const layer = layersApi.get(key);
      if (layer) all.union(new THREE.Box3().setFromObject(layer.group));
    });
    return all;
  }

  function reportCounts(counts) {
    const body = document.body;
    body.setAttribute('data-meshes', String(counts.meshes));
    body.setAttribute('data-points', String(counts.points));
    body.setAttribute('data-cuboids', String(counts.cuboids));
    body.setAttribute('data-voxels', String(counts.voxels));
    body.setAttribute('data-robot-poses', String(counts.poses));
    body.setAttribute('data-frames', String(counts.frames));
    body.setAttribute('data-ready', '1');
  }

  function main() {
    const data = readData();
    const view = makeView();
    const layersApi = makeLayers(view.scene, view.requestRender);
    const counts = { meshes: 0, points: 0, cuboids: 0, voxels: 0, poses: 0, frames: 0 };
    const meshes = addSceneLayers(data, layersApi, counts);
    const robot = data.robot ? addRobotLayers(data.robot, layersApi, counts) : { track: null, owners: [], base: null };
    if (data.contact) {
      const layer = layersApi.add('contact', 'Contact (red)', true, CONTACT_COLOR);
      view.beforeRender.push(buildContact(data.contact, robot.owners, meshes.byName, layer));
    }
    if (data.cameras) {
      const layer = layersApi.add('cameras', 'Camera frusta', true, null, data.cameras.length);
      buildCameras(data.cameras, layer);
    }
    addEnvironment(view.scene, layersApi);
    let timebar = null;
    if (robot.track) {
      timebar = makeTimebar(robot.track, view.requestRender);
      view.beforeRender.unshift(function (t) { if (timebar.tick(t)) view.requestRender(); });
    }
    buildPanel(data, counts);
    installViewKeys(view, { table: meshes.table, all: sceneBounds(view.scene, layersApi) }, robot.base);
    applyHashOptions(layersApi, timebar);
    view.draw(performance.now());
    reportCounts(counts);
  }

  try {
    main();
  } catch (err) {
    reportError(err);
  }
})();
