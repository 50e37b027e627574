#!/bin/sh
# Renders a surface frame of `flotsam run SCENE --surface` (frames/surface_NNNNN.obj)
# to a PNG: writes a self-contained page (three.js from Debian's libjs-three, the OBJ
# inlined) and screenshots it with headless Chromium.
#
#   assets/images/render_surface.sh OBJ PNG [--title TEXT] [--box X0,Y0,Z0,X1,Y1,Z1]
#                                   [--page HTML]
#
# The object `water` is drawn in a shaded blue, every other object (the bodies) in a
# light grey; y is up (the scenes' default gravity). --box draws the container, in
# metres, as a grey outline on a floor; without it the floor lies under the mesh.
# --page keeps the page (it opens in any browser); Chromium is `chromium`, or
# $FLOTSAM_CHROMIUM. Exit 2 on bad arguments, 3 when Chromium writes no picture.
# Needs: libjs-three, chromium.
set -eu

usage() {
  echo "usage: $0 OBJ PNG [--title TEXT] [--box X0,Y0,Z0,X1,Y1,Z1] [--page HTML]" >&2
  exit 2
}

[ $# -ge 2 ] || usage
obj=$1
png=$2
shift 2
title=""
box=""
keep=""
while [ $# -gt 0 ]; do
  case $1 in
    --title) [ $# -ge 2 ] || usage; title=$2; shift 2 ;;
    --box) [ $# -ge 2 ] || usage; box=$2; shift 2 ;;
    --page) [ $# -ge 2 ] || usage; keep=$2; shift 2 ;;
    *) usage ;;
  esac
done

three=/usr/share/javascript/three/three.min.js
loader=/usr/share/javascript/three/examples/js/loaders/OBJLoader.js
for f in "$three" "$loader"; do
  [ -r "$f" ] || { echo "error: $f: not found (apt-get install libjs-three)" >&2; exit 2; }
done
[ -r "$obj" ] || { echo "error: $obj: cannot read" >&2; exit 2; }
grep -q '^o water' "$obj" || { echo "error: $obj: no object 'water'" >&2; exit 2; }
if [ -n "$box" ]; then
  echo "$box" | grep -Eq '^(-?[0-9.]+(e-?[0-9]+)?,){5}-?[0-9.]+(e-?[0-9]+)?$' ||
    { echo "error: --box: six numbers X0,Y0,Z0,X1,Y1,Z1, got '$box'" >&2; exit 2; }
fi
# The title goes into the page as text: keep what cannot break out of an element.
title=$(printf '%s' "$title" | tr -d '<>&"')

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
page=$work/page.html
{
  cat <<EOF
<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>$title</title>
<style>
  html, body { margin: 0; height: 100%; background: #20232a; overflow: hidden; }
  #title { position: absolute; left: 16px; top: 12px; color: #e8e8e8;
           font: 20px sans-serif; }
</style></head><body>
<div id="title">$title</div>
<script type="text/plain" id="obj">
EOF
  cat "$obj"
  printf '</script>\n<script>\n'
  cat "$three"
  printf '\n</script>\n<script>\n'
  cat "$loader"
  printf '\n</script>\n<script>\nconst BOX = [%s];\n' "$box"
  cat <<'EOF'
const group = new THREE.OBJLoader().parse(document.getElementById('obj').textContent);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x20232a);
const water = new THREE.MeshStandardMaterial({ color: 0x2a7fd4, roughness: 0.25, metalness: 0.1 });
const solid = new THREE.MeshStandardMaterial({ color: 0xc8c8c8, roughness: 0.6 });
group.traverse((o) => {
  if (o.isMesh) o.material = o.name === 'water' ? water : solid;
});
scene.add(group);

// What to frame: the container when given, else the mesh's bounding box.
const bounds = new THREE.Box3().setFromObject(group);
const frame = BOX.length === 6
  ? new THREE.Box3(new THREE.Vector3(BOX[0], BOX[1], BOX[2]), new THREE.Vector3(BOX[3], BOX[4], BOX[5]))
  : bounds.clone();
const centre = frame.getCenter(new THREE.Vector3());
const size = frame.getSize(new THREE.Vector3());
const radius = size.length() / 2;

// A grey floor under the frame and, with a container, its edges.
const floorY = frame.min.y - 1e-4 * radius;
const floor = new THREE.Mesh(
  new THREE.PlaneBufferGeometry(size.x * 1.3, size.z * 1.6),
  new THREE.MeshStandardMaterial({ color: 0x6b6e75, roughness: 0.9 }));
floor.rotation.x = -Math.PI / 2;
floor.position.set(centre.x, floorY, centre.z);
scene.add(floor);
if (BOX.length === 6) {
  const edges = new THREE.LineSegments(
    new THREE.EdgesGeometry(new THREE.BoxBufferGeometry(size.x, size.y, size.z)),
    new THREE.LineBasicMaterial({ color: 0xb0b3ba }));
  edges.position.copy(centre);
  scene.add(edges);
}

scene.add(new THREE.HemisphereLight(0xdde8ff, 0x404048, 0.6));
const sun = new THREE.DirectionalLight(0xffffff, 0.9);
sun.position.set(centre.x + radius, centre.y + 2 * radius, centre.z + 1.5 * radius);
scene.add(sun);
const fill = new THREE.DirectionalLight(0xffffff, 0.3);
fill.position.set(centre.x - 2 * radius, centre.y + radius, centre.z - radius);
scene.add(fill);

// An oblique view: from the front right, above, the whole frame in sight.
const camera = new THREE.PerspectiveCamera(35, window.innerWidth / window.innerHeight,
                                           radius / 100, radius * 100);
const fov = THREE.MathUtils ? THREE.MathUtils.degToRad(35) : 35 * Math.PI / 180;
const distance = 0.8 * radius / Math.sin(fov / 2);
const direction = new THREE.Vector3(0.35, 0.6, 1.0).normalize();
camera.position.copy(centre).addScaledVector(direction, distance);
camera.lookAt(centre);

const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(1);
renderer.setSize(window.innerWidth, window.innerHeight);
document.body.appendChild(renderer.domElement);
renderer.render(scene, camera);
document.title = 'rendered';
</script>
</body></html>
EOF
} >"$page"

chromium=${FLOTSAM_CHROMIUM:-chromium}
profile=$work/profile
mkdir -p "$profile"
rm -f "$png"
HOME=$profile "$chromium" --headless --no-sandbox --use-gl=swiftshader \
  --enable-unsafe-swiftshader --no-first-run --hide-scrollbars \
  --user-data-dir="$profile" --window-size=1200,700 --virtual-time-budget=5000 \
  --screenshot="$(realpath -m "$png")" "file://$page" 2>"$work/err" ||
  { cat "$work/err" >&2; exit 3; }
[ -s "$png" ] || { cat "$work/err" >&2; echo "error: $png: not written" >&2; exit 3; }
[ -z "$keep" ] || cp "$page" "$keep"
echo "$png: $(wc -c <"$png") bytes"
