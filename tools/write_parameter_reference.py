"""Write docs/parameters.md from the config schema (run after editing the schema)."""

from pathlib import Path

from otmorph.parameters import markdown_reference

TARGET = Path(__file__).resolve().parents[1] / "docs" / "parameters.md"

if __name__ == "__main__":
    TARGET.write_text(markdown_reference(), encoding="utf-8")
    print(f"wrote {TARGET}")
