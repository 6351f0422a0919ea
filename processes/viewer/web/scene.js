// Draws foxglove.SceneUpdate entities (cubes, spheres, cylinders, arrows, lines) with three.js. One group per entity
// id, rebuilt when its entity arrives (the viewer sends the whole scene at its derived rate).
import * as THREE from 'three';

function color(c) {
  return { color: new THREE.Color(c.r, c.g, c.b), transparent: c.a < 1, opacity: c.a };
}
function place(obj, pose) {
  obj.position.set(pose.position.x, pose.position.y, pose.position.z);
  const o = pose.orientation;
  obj.quaternion.set(o.x, o.y, o.z, o.w);
}
function dispose(group) {
  group.traverse((o) => {
    if (o.geometry && !o.geometry.userData.shared) o.geometry.dispose();
    if (o.material) o.material.dispose();
  });
}

const unitBox = new THREE.BoxGeometry(1, 1, 1);
const unitSphere = new THREE.SphereGeometry(0.5, 16, 12);
// three's cylinders run along y; Foxglove's along z.
const unitCylinder = new THREE.CylinderGeometry(0.5, 0.5, 1, 20).rotateX(Math.PI / 2);
const shaft = new THREE.CylinderGeometry(0.5, 0.5, 1, 10).rotateZ(-Math.PI / 2).translate(0.5, 0, 0);
const head = new THREE.ConeGeometry(0.5, 1, 12).rotateZ(-Math.PI / 2).translate(0.5, 0, 0);

for (const g of [unitBox, unitSphere, unitCylinder, shaft, head]) g.userData.shared = true;

export class SceneDrawer {
  constructor(root) {
    this.root = root;
    this.groups = new Map();
  }
  update(msg) {
    for (const e of msg.entities || []) {
      const old = this.groups.get(e.id);
      if (old) {
        this.root.remove(old);
        dispose(old);
      }
      const g = new THREE.Group();
      g.name = e.id;
      for (const c of e.cubes || []) {
        const m = new THREE.Mesh(unitBox, new THREE.MeshLambertMaterial(color(c.color)));
        place(m, c.pose);
        m.scale.set(c.size.x, c.size.y, c.size.z);
        g.add(m);
      }
      for (const s of e.spheres || []) {
        const m = new THREE.Mesh(unitSphere, new THREE.MeshLambertMaterial(color(s.color)));
        place(m, s.pose);
        m.scale.set(s.size.x, s.size.y, s.size.z);
        g.add(m);
      }
      for (const c of e.cylinders || []) {
        const m = new THREE.Mesh(unitCylinder, new THREE.MeshLambertMaterial(color(c.color)));
        place(m, c.pose);
        m.scale.set(c.size.x, c.size.y, c.size.z);
        g.add(m);
      }
      for (const a of e.arrows || []) {
        const grp = new THREE.Group();
        place(grp, a.pose);
        const mat = new THREE.MeshBasicMaterial(color(a.color));
        const s = new THREE.Mesh(shaft, mat);
        s.scale.set(a.shaft_length, a.shaft_diameter, a.shaft_diameter);
        const h = new THREE.Mesh(head, mat);
        h.position.x = a.shaft_length;
        h.scale.set(a.head_length, a.head_diameter, a.head_diameter);
        grp.add(s, h);
        g.add(grp);
      }
      for (const l of e.lines || []) {
        const pts = l.points.map((p) => new THREE.Vector3(p.x, p.y, p.z));
        if (pts.length < 2) continue;
        const geo = new THREE.BufferGeometry().setFromPoints(pts);
        const mat = new THREE.LineBasicMaterial(color(l.color));
        const obj = l.type === 1 ? new THREE.LineLoop(geo, mat) : l.type === 2 ? new THREE.LineSegments(geo, mat) : new THREE.Line(geo, mat);
        place(obj, l.pose);
        g.add(obj);
      }
      this.root.add(g);
      this.groups.set(e.id, g);
    }
  }
}
