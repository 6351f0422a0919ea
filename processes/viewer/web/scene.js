// Draws foxglove.SceneUpdate entities (cubes, spheres, cylinders, arrows, lines) with three.js. One group per entity
// id; the viewer sends the whole scene at its derived rate (50 Hz), so an update changes the objects in place:
// meshes and line objects are kept per entity and primitive, only their poses, scales and points are written, and
// materials are shared per (kind, colour) and never disposed. Disposing a material releases its shader program
// when it was the last user, and the next render then compiles and links it again: done per update, that was
// 67-77 % of the page's main thread (getProgramInfoLog waiting for the link) and capped the page at 8-20 fps.
import * as THREE from 'three';

const materials = new Map();
// A shared material per kind and colour (a bounded set: the scene's colours are few, the paths' alphas at most
// max_paths * (max_paths + 1) / 2 values).
function material(kind, c) {
  const key = `${kind} ${c.r.toFixed(3)} ${c.g.toFixed(3)} ${c.b.toFixed(3)} ${c.a.toFixed(3)}`;
  let m = materials.get(key);
  if (!m) {
    const p = { color: new THREE.Color(c.r, c.g, c.b), transparent: c.a < 1, opacity: c.a };
    m = kind === 'lambert' ? new THREE.MeshLambertMaterial(p) : kind === 'basic' ? new THREE.MeshBasicMaterial(p)
      : new THREE.LineBasicMaterial(p);
    materials.set(key, m);
  }
  return m;
}
function place(obj, pose) {
  obj.position.set(pose.position.x, pose.position.y, pose.position.z);
  const o = pose.orientation;
  obj.quaternion.set(o.x, o.y, o.z, o.w);
}

const unitBox = new THREE.BoxGeometry(1, 1, 1);
const unitSphere = new THREE.SphereGeometry(0.5, 16, 12);
// three's cylinders run along y; Foxglove's along z.
const unitCylinder = new THREE.CylinderGeometry(0.5, 0.5, 1, 20).rotateX(Math.PI / 2);
const shaft = new THREE.CylinderGeometry(0.5, 0.5, 1, 10).rotateZ(-Math.PI / 2).translate(0.5, 0, 0);
const head = new THREE.ConeGeometry(0.5, 1, 12).rotateZ(-Math.PI / 2).translate(0.5, 0, 0);

// Keeps pool[0 .. items.length) in step with items: make(item) for a missing object, set(obj, item) for every one
// (false: the object cannot take this item and is made again); extra objects are removed (drop(obj) frees theirs).
function sync(group, pool, items, make, set, drop) {
  for (let i = 0; i < items.length; ++i) {
    if (pool[i] && !set(pool[i], items[i])) {
      group.remove(pool[i]);
      if (drop) drop(pool[i]);
      pool[i] = null;
    }
    if (!pool[i]) {
      pool[i] = make(items[i]);
      set(pool[i], items[i]);
      group.add(pool[i]);
    }
  }
  while (pool.length > items.length) {
    const o = pool.pop();
    group.remove(o);
    if (drop) drop(o);
  }
}
function setMesh(kind) {
  return (m, s) => {
    m.material = material(kind, s.color);
    place(m, s.pose);
    m.scale.set(s.size.x, s.size.y, s.size.z);
    return true;
  };
}
function makeArrow() {
  const grp = new THREE.Group();
  grp.add(new THREE.Mesh(shaft), new THREE.Mesh(head));
  return grp;
}
function setArrow(grp, a) {
  const [s, h] = grp.children;
  s.material = h.material = material('basic', a.color);
  place(grp, a.pose);
  s.scale.set(a.shaft_length, a.shaft_diameter, a.shaft_diameter);
  h.position.x = a.shaft_length;
  h.scale.set(a.head_length, a.head_diameter, a.head_diameter);
  return true;
}
const LINE_TYPES = [THREE.Line, THREE.LineLoop, THREE.LineSegments];  // Foxglove: LINE_STRIP, LINE_LOOP, LINE_LIST
function makeLine(l) {
  const geo = new THREE.BufferGeometry();
  const obj = new (LINE_TYPES[l.type] || THREE.Line)(geo);
  // The points change in place: a bounding sphere computed once would cull a path that grew out of it.
  obj.frustumCulled = false;
  obj.userData.type = l.type;
  return obj;
}
function setLine(obj, l) {
  if (obj.userData.type !== l.type) return false;
  obj.material = material('line', l.color);
  place(obj, l.pose);
  const n = l.points.length;
  let attr = obj.geometry.getAttribute('position');
  if (!attr || attr.count < n) {
    // Room to grow (a path gains points at every update): reallocated only when full, to twice the size.
    attr = new THREE.BufferAttribute(new Float32Array(3 * Math.max(16, 2 * n)), 3);
    attr.setUsage(THREE.DynamicDrawUsage);
    obj.geometry.setAttribute('position', attr);
    obj.userData.n = -1;
  }
  // Uploaded only when a point changed (the GMM's ellipses and a finished path's points stay the same).
  const a = attr.array;
  let changed = obj.userData.n !== n;
  for (let i = 0; i < n; ++i) {
    const p = l.points[i];
    const x = Math.fround(p.x), y = Math.fround(p.y), z = Math.fround(p.z);
    if (a[3 * i] !== x || a[3 * i + 1] !== y || a[3 * i + 2] !== z) {
      a[3 * i] = x, a[3 * i + 1] = y, a[3 * i + 2] = z;
      changed = true;
    }
  }
  if (changed) {
    attr.needsUpdate = true;
    obj.userData.n = n;
    obj.geometry.setDrawRange(0, n);
  }
  obj.visible = n >= 2;
  return true;
}
const dropLine = (obj) => obj.geometry.dispose();

export class SceneDrawer {
  constructor(root) {
    this.root = root;
    this.entities = new Map();  // id -> { group, cubes: [], spheres: [], cylinders: [], arrows: [], lines: [] }
  }
  remove(id) {
    const e = this.entities.get(id);
    if (!e) return;
    this.root.remove(e.group);
    for (const l of e.lines) dropLine(l);
    this.entities.delete(id);
  }
  update(msg) {
    for (const d of msg.deletions || []) {
      if (d.type === 1) for (const id of [...this.entities.keys()]) this.remove(id);  // ALL
      else this.remove(d.id);  // MATCHING_ID
    }
    for (const e of msg.entities || []) {
      let d = this.entities.get(e.id);
      if (!d) {
        d = { group: new THREE.Group(), cubes: [], spheres: [], cylinders: [], arrows: [], lines: [] };
        d.group.name = e.id;
        this.root.add(d.group);
        this.entities.set(e.id, d);
      }
      const g = d.group;
      sync(g, d.cubes, e.cubes || [], () => new THREE.Mesh(unitBox), setMesh('lambert'));
      sync(g, d.spheres, e.spheres || [], () => new THREE.Mesh(unitSphere), setMesh('lambert'));
      sync(g, d.cylinders, e.cylinders || [], () => new THREE.Mesh(unitCylinder), setMesh('lambert'));
      sync(g, d.arrows, e.arrows || [], makeArrow, setArrow);
      sync(g, d.lines, e.lines || [], makeLine, setLine, dropLine);
    }
  }
}
