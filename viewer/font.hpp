// A tiny built-in 5x7 bitmap font for HUD and poster labels (ASCII; lower case is drawn as
// upper case; unknown characters as a box).
#ifndef CAVERN_VIEWER_FONT_HPP
#define CAVERN_VIEWER_FONT_HPP

#include <string>

#include "viewer/render.hpp"

namespace cavern::viewer {

// Pixel width of text at a scale (each glyph cell is 6 x 8 pixels at scale 1).
int text_width(const std::string& s, int scale);
inline int text_height(int scale) { return 8 * scale; }
// Draws text with its top-left corner at (x, y); shadow draws a dark outline first.
void draw_text(Image& img, int x, int y, const std::string& s, Rgba c, int scale,
               bool shadow = true);
// A filled rectangle blended over the image.
void fill_rect(Image& img, int x, int y, int w, int h, Rgba c);

}  // namespace cavern::viewer

#endif
