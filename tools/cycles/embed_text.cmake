# embed_text.cmake - writes the file IN as the C array pn_cyc_driver_text (NUL-terminated) to OUT.
file(READ ${IN} HEX HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," BYTES "${HEX}")
string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" BYTES "${BYTES}")
file(WRITE ${OUT} "/* generated from cycles_driver.py by embed_text.cmake: do not edit */\nconst char pn_cyc_driver_text[] = {\n${BYTES}0x00};\n")
