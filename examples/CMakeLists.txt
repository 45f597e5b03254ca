# Examples: one idea per file. The data under data/ is made by data/make-data.sh.
