// world.js: the bus's MuJoCo world in 3D ([data-pane="world"] canvas), with
// three.js r111 from Debian's libjs-three (global THREE, OrbitControls). One
// scene, one renderer; the page's one animation frame (main.js) draws the
// latest poses the stream delivered, never a message handler. Geoms are drawn
// as their MJCF type (plane, box, sphere, capsule, cylinder, ellipsoid; a mesh
// as its bounding box), coloured from rgba. MuJoCo is z-up, like the camera here.
import { store } from "./store.js";
import { el } from "./format.js";

let box, note, renderer, scene, camera, controls;
let bodies = [];        // body id -> THREE.Group (world frame)
let builtFrom = null;   // the store.world object the scene was built from
let drawnPoses = -1;
let dirty = true;
let fitted = false;
let visible = true;     // the canvas is on screen (nothing is drawn while it is not)
let lastPoses = null;   // the poses last applied: a frame is drawn only when one moved
const STILL = 1e-5;     // m, or quaternion units: below this a pose has not moved

function material(rgba) {
  const [r, g, b, a] = rgba || [0.5, 0.5, 0.5, 1];
  return new THREE.MeshLambertMaterial({ color: new THREE.Color(r, g, b), transparent: a < 1, opacity: a });
}

// MuJoCo's cylinders and capsules run along their z axis; three's along y.
function alongZ(geom) {
  geom.rotateX(Math.PI / 2);
  return geom;
}

function mesh(g, extent) {
  const [a, b, c] = g.size;
  const m = material(g.rgba);
  switch (g.type) {
    case "plane": {
      const hx = a > 0 ? a : extent, hy = b > 0 ? b : extent;
      const grp = new THREE.Group();
      grp.add(new THREE.Mesh(new THREE.PlaneBufferGeometry(2 * hx, 2 * hy), m));
      const grid = new THREE.GridHelper(2 * Math.max(hx, hy), 20, 0x888888, 0xbbbbbb);
      grid.rotateX(Math.PI / 2);
      grid.position.z = 0.0005;
      grp.add(grid);
      return grp;
    }
    case "sphere":
      return new THREE.Mesh(new THREE.SphereBufferGeometry(a, 24, 16), m);
    case "ellipsoid": {
      const s = new THREE.Mesh(new THREE.SphereBufferGeometry(1, 24, 16), m);
      s.scale.set(a, b, c);
      return s;
    }
    case "cylinder":
      return new THREE.Mesh(alongZ(new THREE.CylinderBufferGeometry(a, a, 2 * b, 24)), m);
    case "capsule": {
      const grp = new THREE.Group();
      grp.add(new THREE.Mesh(alongZ(new THREE.CylinderBufferGeometry(a, a, 2 * b, 24, 1, true)), m));
      for (const z of [-b, b]) {
        const cap = new THREE.Mesh(new THREE.SphereBufferGeometry(a, 24, 12), m);
        cap.position.z = z;
        grp.add(cap);
      }
      return grp;
    }
    case "box":
    case "mesh":
    default:
      return new THREE.Mesh(new THREE.BoxBufferGeometry(2 * a, 2 * b, 2 * c), m);
  }
}

function setPose(obj, p) {
  obj.position.set(p[0], p[1], p[2]);
  obj.quaternion.set(p[4], p[5], p[6], p[3]); // MuJoCo [w,x,y,z] -> three (x,y,z,w)
}

function extentOf(w) {
  let e = 0;
  for (const b of w.bodies) e = Math.max(e, Math.abs(b.pos[0]), Math.abs(b.pos[1]), Math.abs(b.pos[2]));
  for (const g of w.geoms) if (g.type !== "plane") e = Math.max(e, ...g.size.map(Math.abs));
  return Math.max(0.1, 3 * e);
}

function build(w) {
  scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f6f8);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 0.8));
  const sun = new THREE.DirectionalLight(0xffffff, 0.6);
  sun.position.set(1, -2, 3);
  scene.add(sun);
  const extent = extentOf(w);
  bodies = w.bodies.map((b) => {
    const grp = new THREE.Group();
    setPose(grp, b.pos.concat(b.quat));
    scene.add(grp);
    return grp;
  });
  for (const g of w.geoms) {
    const m = mesh(g, extent);
    setPose(m, g.pos.concat(g.quat));
    (bodies[g.body] || scene).add(m);
  }
  fitted = false;
}

function fit() {
  scene.updateMatrixWorld(true); // the bodies' poses, before their geoms are measured
  const bb = new THREE.Box3();
  scene.traverse((o) => {
    if (o.isMesh && o.geometry.type !== "PlaneBufferGeometry") bb.expandByObject(o);
  });
  if (bb.isEmpty()) return;
  const c = bb.getCenter(new THREE.Vector3());
  const r = Math.max(0.05, bb.getSize(new THREE.Vector3()).length());
  camera.near = r / 100;
  camera.far = r * 100;
  camera.position.set(c.x + 0.8 * r, c.y - 0.95 * r, c.z + 0.55 * r);
  camera.updateProjectionMatrix();
  controls.target.copy(c);
  controls.update();
  fitted = true;
}

function moved(ps) {
  if (!lastPoses || lastPoses.length !== ps.length) return true;
  for (let i = 0; i < ps.length; i++)
    for (let k = 0; k < 7; k++) if (Math.abs(ps[i][k] - lastPoses[i][k]) > STILL) return true;
  return false;
}

/// Builds the view inside `root` (a canvas, or a note when there is no world).
export function mount(root) {
  box = el("div", { class: "world-box" });
  box.hidden = true;
  note = el("p", { class: "hint", "data-field": "world-note" }, "reading the world…");
  root.append(note, box);
  if (typeof THREE === "undefined") { note.textContent = "three.js did not load"; return; }
  renderer = new THREE.WebGLRenderer({ antialias: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  box.append(renderer.domElement);
  camera = new THREE.PerspectiveCamera(45, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.addEventListener("change", () => { dirty = true; });
  new ResizeObserver(() => { dirty = true; }).observe(box);
  new IntersectionObserver((es) => { visible = es[es.length - 1].isIntersecting; dirty = true; }).observe(box);
}

/// Called by the page's animation frame: rebuilds on a new world, applies the latest poses, draws.
export function frame() {
  if (!renderer) return;
  const w = store.world;
  if (w !== builtFrom) {
    builtFrom = w;
    drawnPoses = -1;
    const has = w && w.physics === "mujoco" && w.bodies.length > 0;
    box.hidden = !has;
    note.textContent = !w ? "no world read yet (the daemon is not reachable)"
      : has ? "" : "no world: this bus runs --physics " + w.physics + " (nothing to draw)";
    note.hidden = !!has;
    if (!has) { scene = null; return; }
    build(w);
    lastPoses = null;
    dirty = true;
  }
  if (!scene) return;
  if (store.poses && drawnPoses !== store.version.poses) {
    drawnPoses = store.version.poses;
    const ps = store.poses.poses;
    if (moved(ps)) {
      for (let i = 0; i < ps.length && i < bodies.length; i++) setPose(bodies[i], ps[i]);
      lastPoses = ps;
      dirty = true;
    }
  }
  if (!visible) return;
  const wpx = box.clientWidth, hpx = box.clientHeight;
  const size = renderer.getSize(new THREE.Vector2());
  if (wpx && hpx && (size.x !== wpx || size.y !== hpx)) {
    renderer.setSize(wpx, hpx);
    camera.aspect = wpx / hpx;
    camera.updateProjectionMatrix();
    dirty = true;
  }
  if (!fitted) fit();
  if (dirty) { dirty = false; renderer.render(scene, camera); }
}
