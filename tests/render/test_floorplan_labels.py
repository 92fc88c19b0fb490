"""Floor-plan labels are placed inside the image and never over one another (`place_labels`)."""

from embodied.render.floorplan import Label, place_labels


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def test_labels_at_one_spot_and_at_the_edges_are_moved_apart_and_inside():
    labels = [Label("<tvstand> (101)", 400, 300, 7), Label("<tv> (109)", 400, 300, 7), Label("<bathroomcounter> (12)", 2, 300, 7),
              Label("athing (1)", 639, 1, 5.5), Label("robot (1)", 400, 479, 8)]  # fmt: skip
    spots = place_labels(labels, 640, 480)
    boxes = [lab.box(u, v) for lab, (u, v) in zip(labels, spots, strict=True)]
    assert all(b[0] >= 0 and b[2] <= 640 and b[1] >= 0 and b[3] <= 480 for b in boxes)
    assert not any(_overlap(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1 :])
    assert spots[0] == (400, 300)  # a label with room stays where it was anchored
