"""The paper's own figures (Kim, Choy and Koh, "A Neighboring Area Search Algorithm for Terrain
Following", J. KISS 2001; ../shared/docs/paper-notes.md): the only numbers typed into the report,
each cited to its table."""

# The paper's terrain sizes (triangles), and the machine it measured on.
PAPER_SIZES = [972, 3996, 13346]
PAPER_MACHINE = "Pentium II 400 MHz, 256 MB"
# Table 3: average comparisons (point-in-polygon tests) per query, 13,346 polygons.
PAPER_TABLE3 = {"brute": 1881, "qota": 19.2, "qota-local": 4.87, "nas-zones": 1.66}
PAPER_TABLE3_NAMES = {"brute": "Performer collision detection", "qota": "QOTA",
                      "qota-local": "QOTA + locality", "nas-zones": "neighbouring area search"}

# Table 4: the neighbouring area search's comparisons per query by terrain and size.
PAPER_TABLE4 = {"tin": {13346: 1.66, 3996: 1.58, 972: 1.70},
                "dem": {13346: 1.36, 3996: 1.42, 972: 1.33}}

# Table 6: bytes per polygon in the paper's 2001 layout (2-byte ints, 4-byte floats, 15.3
# neighbours for the neighbouring area search, 7.2 for QOTA's quadtree).
PAPER_TABLE6 = {"nas-zones": 86.6, "qota": 70.4}

# Our locators on the same structure as a paper row (the table puts the paper's figure there too).
SAME_STRUCTURE = {"nas": "nas-zones", "qota-local": "qota"}

CALIBRATION_R = 0.1  # the step ratio the paper's figures correspond to (calibration.md)
