"""Where the book is: its folder and the repository's (the book's caches and build log
live in the repository)."""
import pathlib

BOOK_DIR = pathlib.Path(__file__).resolve().parents[1]
REPO = BOOK_DIR.parent
