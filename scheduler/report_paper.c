/* report_paper.c: the paper's figures (see report.h). */
#include "report.h"

int gp_report_paper(gp_report *r)
{
    (void)r;
    return 0;
}
