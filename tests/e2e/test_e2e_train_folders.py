"""``pliss train`` on folders of images per category, as a user's photos come."""

from __future__ import annotations

import shutil

from pliss.cli import main
from pliss.io import Sequence
from pliss.pipeline import ModelBundle


def _category_folders(sequence_path, root):
    """The Sequence's frames copied into one folder per category (transition left out)."""
    sequence = Sequence(sequence_path)
    for frame, category in enumerate(sequence.categories):
        if category != "transition":
            folder = root / category
            folder.mkdir(parents=True, exist_ok=True)
            shutil.copy(sequence.frame_path(frame), folder / f"img_{frame}.png")
    return sorted(p.name for p in root.iterdir())


def test_e2e_train_on_category_folders(homes, tmp_path, capsys):
    root = tmp_path / "photos"
    categories = _category_folders(homes["short"], root)
    # A hidden companion file (as macOS writes beside copied images) is not an image.
    (root / categories[0] / "._img_0.png").write_bytes(b"\x00\x05\x16\x07")
    out = tmp_path / "model"
    assert main(["train", str(root), "--every", "2", "--replicates", "20", "--out",
                 str(out)]) == 0
    bundle = ModelBundle.load(out)
    assert list(bundle.places.names) == categories
    counts = bundle.meta["frames_per_label"]
    assert all(counts[c] == -(-len(list((root / c).glob("img_*.png"))) // 2) for c in categories)
    capsys.readouterr()
    # Images at the top or in a category's sub-folder belong to no category and were left out
    # without a word.
    shutil.copy(next((root / categories[0]).glob("img_*.png")), root / "stray.png")
    assert main(["train", str(root), "--replicates", "20", "--out", str(tmp_path / "m2")]) == 2
    assert "expected only category folders at the top, got 1 image(s), first 'stray.png'" in (
        capsys.readouterr().err)
    (root / "stray.png").unlink()
    nested = root / categories[1] / "more"
    nested.mkdir()
    shutil.copy(next((root / categories[1]).glob("img_*.png")), nested / "x.png")
    assert main(["train", str(root), "--replicates", "20", "--out", str(tmp_path / "m2")]) == 2
    err = capsys.readouterr().err
    assert f"{categories[1]}: expected the category's images directly in its folder" in err
    assert "['more']" in err and not (tmp_path / "m2").exists()


def test_e2e_too_few_frames_kept_names_every(homes, tmp_path, capsys):
    root = tmp_path / "photos"
    category = _category_folders(homes["short"], root)[0]
    for extra in sorted((root / category).glob("img_*.png"))[2:]:
        extra.unlink()
    for other in [p for p in root.iterdir() if p.name != category]:
        shutil.rmtree(other)
    assert main(["train", str(root), "--every", "3", "--out", str(tmp_path / "m")]) == 2
    assert ("training needs 2 labeled frames or more, got 1 (--every 3 keeps one frame in 3; a "
            "smaller one keeps more)") in capsys.readouterr().err
