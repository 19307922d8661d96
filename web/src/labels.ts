// SPDX-License-Identifier: BSD-3-Clause
// Labels beside markers that do not print over each other: each label tries a few places around
// its marker, in order, and takes the first that overlaps no label placed before it and no
// marker. Labels are placed in priority order (the selected point first, then points near the
// slice, then the rest); a label with no free place is left out, its marker still drawn.

export interface LabelRequest {
  text: string;
  x: number; // the marker's centre, screen px
  y: number;
  radius: number; // the marker's radius, screen px
  priority: number; // higher is placed first
}

export interface Box {
  left: number;
  top: number;
  right: number;
  bottom: number;
}

export interface PlacedLabel {
  text: string;
  box: Box; // where the text's box lies
  x: number; // where fillText draws it (left, baseline)
  y: number;
  request: number; // index into the requests
}

const overlaps = (a: Box, b: Box) => a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;

/** `width(text)` measures a label; `height` is the font's line height; `gap` the space between a
 * marker and its label. Returns the labels placed, in the order they were placed. */
export function placeLabels(requests: LabelRequest[], width: (text: string) => number, height: number, gap: number): PlacedLabel[] {
  const order = requests.map((_, i) => i).sort((a, b) => requests[b].priority - requests[a].priority || a - b);
  const markers: Box[] = requests.map((r) => ({ left: r.x - r.radius, top: r.y - r.radius, right: r.x + r.radius, bottom: r.y + r.radius }));
  const placed: PlacedLabel[] = [];
  for (const i of order) {
    const r = requests[i];
    const w = width(r.text);
    const d = r.radius + gap;
    // Right and up (the usual place), right and down, left and up, left and down, above, below.
    const candidates: [number, number][] = [
      [r.x + d, r.y - d],
      [r.x + d, r.y + d + height],
      [r.x - d - w, r.y - d],
      [r.x - d - w, r.y + d + height],
      [r.x - w / 2, r.y - d - 2],
      [r.x - w / 2, r.y + d + height + 2],
    ];
    for (const [x, baseline] of candidates) {
      const box = { left: x, top: baseline - height, right: x + w, bottom: baseline + 0.25 * height };
      if (placed.some((p) => overlaps(p.box, box))) continue;
      if (markers.some((m, k) => k !== i && overlaps(m, box))) continue;
      placed.push({ text: r.text, box, x, y: baseline, request: i });
      break;
    }
  }
  return placed;
}
